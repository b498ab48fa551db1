# examples/paper-robust.yaml (10 generated paratopes x 3 runs per system) with the calibrated
# readings of examples/paper-calibrated.yaml (docs/assumptions.md, "Calibration"): Eq. 11 with
# step h = 0.1 and the open-space RL rule `distance_no_object`.
#   arbiter run examples/paper-calibrated-robust.yaml   # results/paper-calibrated-robust/
name: paper-calibrated-robust
description: The robust protocol with the calibrated idiotypic reading and RL rules
seed: 2010
robot: pioneer3dx
time_limit: 1500

components:
  pioneer-rl: {object_rule: grew, open_rule: distance_no_object, forward_distance: 0.25, collision_fails: true}

paratopes:
  G: {random: {count: 10, low: 0.50, high: 0.75, seed: 1}}

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05, step: 0.1}}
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
