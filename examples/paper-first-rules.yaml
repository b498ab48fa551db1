# The paper's protocol under the project's FIRST reading of the RL rules, kept as
# the record of what every result before the readings study was measured with: objects (antigens 0-2)
# succeed when Z_min grew, reversing included; open space (antigen 3) after a forward move of
# 0.25 m; Eq. 11 as printed (step 1). Under it no learner learns M1 (docs/findings.md, study 0).
# examples/paper.yaml is the same protocol under the reading chosen by examples/rl-readings.yaml.
#
# The protocol of Whitbrook, Aickelin and Garibaldi, Section 4:
#   stage 1: the idiotypic system I_D and the nine probabilistic systems R1..R9 in maze
#            world M1, 12 runs each: 6 starting from paratope D1 and 6 from D2;
#   stage 2: I_D and the probabilistic system with the best (lowest) mean fitness F in
#            stage 1, in maze world M2, 12 runs each: 6 from D1 and 6 from D3.
# F = (T + phi * sigma) / 2 with phi = mean T / mean sigma over all runs of the stage's
# world (Eqs. 16-17). Run it with:  arbiter run examples/paper-first-rules.yaml
# The format is documented in docs/experiments.md.
name: paper-first-rules
description: Idiotypic vs probabilistic behaviour arbitration (Tables 5 and 6) under the first RL reading
seed: 2010                      # base seed; every run's seed is derived from it
robot: pioneer3dx
time_limit: 1500                # s (the simulator default); T of a run that does not finish

components:
  pioneer-rl: {object_rule: grew, open_rule: distance, forward_distance: 0.25, collision_fails: true}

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
reference: I_D                  # Table 6 compares every system with this one

stages:
  - name: m1
    world: M1
    systems: [I_D, R1, R2, R3, R4, R5, R6, R7, R8, R9]
    runs: {D1: 6, D2: 6}
  - name: m2
    world: M2
    systems:
      - I_D
      - best: [R1, R2, R3, R4, R5, R6, R7, R8, R9]
        in: m1
        by: F
    runs: {D1: 6, D3: 6}

executor: {kind: local}         # all cores; or: arbiter run ... --scheduler tcp://HOST:8786
report: {trajectories: 3, traces: true, plots: true}
