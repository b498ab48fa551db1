# How the RL rules move the ranking (docs/findings.md, study 3). The paper defers its RL scheme
# to ref. [3]; docs/assumptions.md ("RL scores") gives our rules and their variants:
#   object_rule (antigens 0-2): grew | grew_not_reversing | grew_by_margin | cleared
#   open_rule (antigen 3): distance | distance_no_object | distance_zav
#   collision_fails: true | false
# 4 x 3 x 2 = 24 cells; in each, I_D, R4, R8 and RL-only in M1, 2 runs from each of 6
# generated paratopes per system (12 runs, 48 per cell, 1152 in all). Each cell is scored
# on its own (phi of the cell's stage, Eqs. 16-17), so the systems compare within a cell;
# report.md and sweep_ranks.csv give I_D's rank by mean F among the four in every cell.
#   arbiter run examples/rl-sensitivity.yaml  # results/rl-sensitivity/
# About 5 minutes on 2 cores; --scheduler tcp://HOST:8786 runs it on a Dask cluster.
name: rl-sensitivity
description: I_D, R4, R8 and RL-only in M1 under every combination of the RL rules
seed: 2028
robot: pioneer3dx
time_limit: 1500

components:
  pioneer-rl: {object_rule: grew, open_rule: distance, forward_distance: 0.25, collision_fails: true}   # the first reading

paratopes:
  G: {random: {count: 6, low: 0.50, high: 0.75, seed: 28}}

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
  R4: {arbiter: R4}
  R8: {arbiter: R8}
  RL-only: {arbiter: rl-only}
reference: I_D

stages:
  - name: m1
    world: M1
    systems: [I_D, R4, R8, RL-only]
    runs: {G*: 2}

sweep:
  object_rule: {path: components.pioneer-rl.object_rule, values: [grew, grew_not_reversing, grew_by_margin, cleared]}
  open_rule: {path: components.pioneer-rl.open_rule, values: [distance, distance_no_object, distance_zav]}
  collision_fails: {path: components.pioneer-rl.collision_fails, values: [true, false]}

report: {trajectories: 0, traces: false, plots: true, sweep_phi: cell}
