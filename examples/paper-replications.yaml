# The paper's protocol (examples/paper.yaml, the same systems, stages, paratopes and readings)
# run 20 times, from 20 seeds derived from the file's seed, into one results directory:
# the replication as a distribution over seeds. Each replication is the whole protocol:
# I_D, R1-R9 and HAND in M1 (12 runs each, 6 from D1 and 6 from D2), then I_D, that
# replication's best probabilistic system by F and HAND in M2 (6 from D1, 6 from D3).
# The report (report.md, summary.json) gives each system's rank distribution (how often it
# is the best learner in M1, its median rank), Tables 5 and 6 pooled over the replications,
# the power of the paper's design (how often each of its claims holds at 12 runs per system,
# and how many runs per system each would need to hold in 80 % of resamples), and every
# replication's own Tables 5 and 6. 3360 runs; it resumes where it stopped.
#   arbiter run examples/paper-replications.yaml
name: paper-replications
description: The paper's protocol over 20 seeds (Tables 5 and 6 as distributions)
seed: 2010                      # the replications' seeds are derived from it
replications: 20                # the whole protocol once per derived seed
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
report: {trajectories: 0, traces: true, plots: false}   # traces: the lock-ins are counted from them
