# Calibration of the readings the paper leaves open (docs/findings.md, study 5, first half),
# from the paper's own numbers for the idiotypic system alone. The probabilistic
# systems R1-R9 do not run here: their ranking is the held-out prediction that
# examples/paper-calibrated.yaml then tests.
# Targets, I_D in M1 with b = 80, k1 = 0.65, k2 = 0.05: the idiotypic difference rate
# 21 % overall (Table 5's mu for I_D) and 31 % in stalls (Section 6), T = 218 s and
# sigma = 21 stalls (Table 5). A cell's distance is the sum over the four of
# |value - target| / target (report.targets, sweep_targets.csv); the closest cell is
# the calibrated reading (docs/assumptions.md, "Calibration").
# Axes: Eq. 11's step h x the three RL rule options of pioneer-rl (docs/assumptions.md,
# "RL scores"): 5 x 4 x 3 x 2 = 120 cells, 2 runs from each of 6 generated paratopes
# per cell (12 runs, 1440 in all). Concentrations sum to N (total: null): the {b, k1}
# map (examples/ref3-bk1.yaml) shows that sum-1 storage removes the idiotypic
# difference altogether, against ref. [3]'s 20 %.
#   arbiter run examples/calibration.yaml     # results/calibration/sweep_targets.csv
# About 7 minutes on 2 cores; --scheduler tcp://HOST:8786 runs it on a Dask cluster.
name: calibration
description: I_D in M1 over Eq. 11's step and the RL rules, scored against the paper's I_D numbers
seed: 2029
robot: pioneer3dx
time_limit: 1500

components:
  pioneer-rl: {object_rule: grew, open_rule: distance, forward_distance: 0.25, collision_fails: true}   # the first reading

paratopes:
  G: {random: {count: 6, low: 0.50, high: 0.75, seed: 29}}

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05, step: 1.0}}

stages:
  - name: m1
    world: M1
    systems: [I_D]
    runs: {G*: 2}

sweep:
  step: {path: systems.I_D.params.step, values: [1.0, 0.1, 0.03, 0.01, 0.003]}
  object_rule: {path: components.pioneer-rl.object_rule, values: [grew, grew_not_reversing, grew_by_margin, cleared]}
  open_rule: {path: components.pioneer-rl.open_rule, values: [distance, distance_no_object, distance_zav]}
  collision_fails: {path: components.pioneer-rl.collision_fails, values: [true, false]}

report:
  trajectories: 0
  traces: false
  plots: true
  sweep_phi: stage
  targets:
    system: I_D
    stage: m1
    values: {idiotypic_difference_pct: 21, idiotypic_difference_stall_pct: 31, T: 218, stalls: 21}
