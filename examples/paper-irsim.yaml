# examples/paper.yaml (the RL reading chosen by the readings study, and the HAND baseline) on a second
# simulator, IR-SIM 2.12. The worlds are the same mazes M1 and M2, converted to IR-SIM
# objects by the sim plugin sims/arbiter_irsim ("irsim:<world>", docs/worlds.md); the robot,
# its sensors, antigens, antibodies, RL scores and arbiters are unchanged. Only the physics
# (IR-SIM's differential drive and collision state) and the ray casting (IR-SIM's lidar2d and
# its ray kernel) change. Needs the extra: pip install -e '.[irsim]'.
# Run it with:  arbiter run examples/paper-irsim.yaml   (docs/simulators.md compares it
# with examples/paper.yaml; the first reading's comparison is examples/paper-irsim-first-rules.yaml).
name: paper-irsim
description: Tables 5 and 6 of the paper on IR-SIM (paper.yaml's systems in irsim:M1 and irsim:M2)
seed: 2010                      # base seed; every run's seed is derived from it
robot: pioneer3dx
time_limit: 1500                # s (the simulator default); T of a run that does not finish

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
  # object left -> slow right 35, centre -> reverse spin 1, right -> slow left 35, open -> wander
  # max, close -> wander min, stalled -> reverse 1 / 2 alternating, blocked behind -> fast centre,
  # marker -> track blobs (benchmarks/hand_policy.py)
  HAND: {arbiter: table, params: {policy: {0: 6, 1: 0, 2: 7, 3: 11, 4: 12, 5: [14, 15], 6: 3, 7: 13}}}
reference: I_D                  # Table 6 compares every system with this one

stages:
  - name: m1
    world: irsim:M1
    systems: [I_D, R1, R2, R3, R4, R5, R6, R7, R8, R9, HAND]
    runs: {D1: 6, D2: 6}
  - name: m2
    world: irsim:M2
    systems:
      - I_D
      - best: [R1, R2, R3, R4, R5, R6, R7, R8, R9]
        in: m1
        by: F
      - HAND
    runs: {D1: 6, D3: 6}

executor: {kind: local}         # all cores; or: arbiter run ... --scheduler tcp://HOST:8786
report: {trajectories: 3, traces: true, plots: true}
