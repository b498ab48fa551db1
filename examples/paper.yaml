# The protocol of Whitbrook, Aickelin and Garibaldi, Section 4, under the RL reading chosen by
# the readings study (examples/rl-readings.yaml; docs/assumptions.md): open space
# succeeds after a forward move of 0.75 m (reading A), and reversing counts as avoiding an
# object only for an object in the centre (reading B); Eq. 11 as printed (step 1). These are
# the pioneer-rl defaults, written out below. The project's first reading is kept in
# examples/paper-first-rules.yaml. HAND, a fixed hand policy (the `table` arbiter), is a
# labelled baseline of what the robot and maze allow, not a competitor: it does not enter
# phi, the mean F, Table 6's Holm family or `best`.
#
#   stage 1: the idiotypic system I_D and the nine probabilistic systems R1..R9 in maze
#            world M1, 12 runs each: 6 starting from paratope D1 and 6 from D2;
#   stage 2: I_D and the probabilistic system with the best (lowest) mean fitness F in
#            stage 1, in maze world M2, 12 runs each: 6 from D1 and 6 from D3.
# F = (T + phi * sigma) / 2 with phi = mean T / mean sigma over all runs of the stage's
# world (Eqs. 16-17). Run it with:  arbiter run examples/paper.yaml
# The format is documented in docs/experiments.md.
name: paper
description: Idiotypic vs probabilistic behaviour arbitration (Tables 5 and 6 of the paper)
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
    world: M1
    systems: [I_D, R1, R2, R3, R4, R5, R6, R7, R8, R9, HAND]
    runs: {D1: 6, D2: 6}
  - name: m2
    world: M2
    systems:
      - I_D
      - best: [R1, R2, R3, R4, R5, R6, R7, R8, R9]
        in: m1
        by: F
      - HAND
    runs: {D1: 6, D3: 6}

executor: {kind: local}         # all cores; or: arbiter run ... --scheduler tcp://HOST:8786
report: {trajectories: 3, traces: true, plots: true}
