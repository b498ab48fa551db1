# The paper's protocol (examples/paper.yaml) with the readings the paper leaves open fixed by
# calibration (docs/findings.md, study 5; docs/assumptions.md, "Calibration"): from the paper's own
# numbers for I_D and ref. [3]'s findings only (examples/calibration.yaml, examples/ref3-bk1.yaml),
# never from how R1-R9 fare. Chosen: Eq. 11 integrated with step h = 0.1 (concentrations summing
# to N), and the open-space RL rule `distance_no_object` (moved 0.25 m forward and no object
# within 0.55 m afterwards); the other RL rules as in examples/paper.yaml.
# The R1-R9 ranking against I_D is the held-out prediction.
#   arbiter run examples/paper-calibrated.yaml     # results/paper-calibrated/
name: paper-calibrated
description: The paper's protocol with the calibrated idiotypic reading and RL rules
seed: 2010                      # base seed; every run's seed is derived from it
robot: pioneer3dx
time_limit: 1500                # s (the simulator default); T of a run that does not finish

components:
  pioneer-rl: {object_rule: grew, open_rule: distance_no_object, forward_distance: 0.25, collision_fails: true}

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
