# The readings study (docs/findings.md, study 0): which reading of the RL success rules, which the paper
# defers to its ref. [3], lets the idiotypic system I_D learn M1 as the paper's did?
# I_D alone (b = 80, k1 = 0.65, k2 = 0.05), in M1, over the rule table of pioneer-rl:
#   fd:     open space (antigen 3) succeeds after a forward move of at least fd metres
#           (reading A is 0.75; 0.25 was the first reading);
#   object: the rule of the object antigens 0-2: grew (the first reading), grew_not_reversing,
#           grew_reverse_centre_only (reading B: reversing counts only for an object in the centre);
#   step:   Eq. 11's step h (1: Eq. 11 as printed; 0.1: the last calibration's step).
# 4 x 3 x 2 = 24 cells, 24 runs each (12 generated paratopes x 2): 576 runs.
# The choice of reading is made by report.targets below (sweep_targets.csv, report.md), the
# procedure written in docs/assumptions.md ("The readings study") before any run was read.
# R1-R9 and the table baseline do not run here: their ranking is the held-out prediction.
#   arbiter run examples/rl-readings.yaml
# About 5 minutes on 2 cores.
name: rl-readings
description: I_D in M1 over the RL success rules (open-space distance, object rules) and Eq. 11's step
seed: 2017
robot: pioneer3dx
time_limit: 1500

components:
  pioneer-rl:
    object_rule: grew
    collision_fails: true
    rules: {open: {rule: distance, forward_distance: 0.25}}

paratopes:
  G: {random: {count: 12, low: 0.50, high: 0.75, seed: 17}}

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05, step: 1.0}}

stages:
  - name: m1
    world: M1
    systems: [I_D]
    runs: {G*: 2}

sweep:
  fd: {path: components.pioneer-rl.rules.open.forward_distance, values: [0.25, 0.5, 0.75, 1.0]}
  object: {path: components.pioneer-rl.object_rule, values: [grew, grew_not_reversing, grew_reverse_centre_only]}
  step: {path: systems.I_D.params.step, values: [1.0, 0.1]}

report:
  trajectories: 0
  traces: false
  plots: true
  sweep_phi: stage
  targets:                      # I_D-only evidence: the paper's Table 5 and Section 6, ref. [3]'s ~20 %
    system: I_D
    stage: m1
    values: {T: 218, stalls: 21, idiotypic_difference_pct: 21, idiotypic_difference_stall_pct: 31}
    scale: spread               # each term over the metric's spread across the cells (no target dominates)
    require: {completed_pct: [90, 100]}   # the paper's I_D had no bad run: every run finishes
