# Generalisation (docs/findings.md, study 7): the RL reading chosen on M1 (examples/rl-readings.yaml) on a maze
# it was not chosen on. M1-mirror is M1 reflected left to right (docs/assumptions.md): the same
# course, every turn the other way. The paper's stage-1 systems and the HAND baseline, 6 runs
# from D1 and 6 from D2 each, as in examples/paper.yaml's stage 1; the reading, seeds and
# systems are paper.yaml's.
#   arbiter run examples/generalisation.yaml     # results/generalisation/
# About a minute on 2 cores.
name: generalisation
description: The chosen RL reading on M1 mirrored (I_D, R1-R9 and the HAND baseline)
seed: 2010
robot: pioneer3dx
time_limit: 1500

components:
  pioneer-rl:
    object_rule: grew_reverse_centre_only       # reading B
    rules: {open: {rule: distance, forward_distance: 0.75}}   # reading A
    collision_fails: true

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
  HAND: {arbiter: table, params: {policy: {0: 6, 1: 0, 2: 7, 3: 11, 4: 12, 5: [14, 15], 6: 3, 7: 13}}}
reference: I_D

stages:
  - name: mirror
    world: M1-mirror
    systems: [I_D, R1, R2, R3, R4, R5, R6, R7, R8, R9, HAND]
    runs: {D1: 6, D2: 6}

report: {trajectories: 3, traces: true, plots: true}
