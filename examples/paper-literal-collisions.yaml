# A sensitivity variant of examples/paper-first-rules.yaml (the first RL reading): the same protocol, seeds and systems, with
# the RL scores' collision rule read literally (docs/assumptions.md, "RL scores"). docs/replication.md
# ("The first reading") gives its outcome beside paper-first-rules.yaml's. Run it with:
#   arbiter run examples/paper-literal-collisions.yaml
name: paper-literal-collisions
description: Idiotypic vs probabilistic behaviour arbitration (Tables 5 and 6 of the paper)
seed: 2010                      # base seed; every run's seed is derived from it
robot: pioneer3dx
# the only change from paper-first-rules.yaml: a colliding iteration whose antigen rule says "success"
# scores +0.1 (the RL scores read literally: a collision only doubles a failure's penalty)
components: {pioneer-rl: {collision_fails: false, object_rule: grew, forward_distance: 0.25}}   # the first reading, collisions literal
time_limit: 1500                # s (the simulator default); T of a run that does not finish

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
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
