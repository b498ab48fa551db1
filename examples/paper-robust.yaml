# The paper's protocol (examples/paper.yaml) with more samples (docs/findings.md, study 4):
#   stage 1: I_D and R1-R9 in maze world M1, 3 runs from each of 10 generated initial
#            paratopes (30 runs per system instead of 12 from D1 and D2);
#   stage 2: I_D and the probabilistic system with the best mean F in stage 1, in M2,
#            3 runs from each of the same 10 paratopes.
# G0..G9 are 16 x 8, uniform in [0.50, 0.75] (the paper's range for D1-D3). Table 5
# carries 95 % intervals, Table 6 the Welch levels and their Holm-corrected ones.
#   arbiter run examples/paper-robust.yaml    # results/paper-robust/
# Under the RL reading chosen by examples/rl-readings.yaml, as examples/paper.yaml.
# About 2 minutes on 2 cores.
name: paper-robust
description: Idiotypic vs probabilistic arbitration, Tables 5 and 6 from 10 generated paratopes x 3 runs
seed: 2010
robot: pioneer3dx
time_limit: 1500

components:
  pioneer-rl:
    object_rule: grew_reverse_centre_only       # reading B
    rules: {open: {rule: distance, forward_distance: 0.75}}   # reading A
    collision_fails: true

paratopes:
  G: {random: {count: 10, low: 0.50, high: 0.75, seed: 1}}

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05, step: 1.0}}
  R1: {arbiter: R1}
  R2: {arbiter: R2}
  R3: {arbiter: R3}
  R4: {arbiter: R4}
  R5: {arbiter: R5}
  R6: {arbiter: R6}
  R7: {arbiter: R7}
  R8: {arbiter: R8}
  R9: {arbiter: R9}
reference: I_D

stages:
  - name: m1
    world: M1
    systems: [I_D, R1, R2, R3, R4, R5, R6, R7, R8, R9]
    runs: {G*: 3}
  - name: m2
    world: M2
    systems:
      - I_D
      - best: [R1, R2, R3, R4, R5, R6, R7, R8, R9]
        in: m1
        by: F
    runs: {G*: 3}

executor: {kind: local}
report: {trajectories: 3, traces: true, plots: true}
