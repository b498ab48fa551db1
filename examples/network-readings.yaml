# The network readings study: which reading of the idiotypic network's open sentences gives
# an I_D that changes its mind when stalled, never locks into a failing antibody, and finishes
# M1 and M2 as the paper's did? I_D alone (k1 = 0.65, k2 = 0.05), under the chosen RL reading
# (A + B: the pioneer-rl defaults), in M1 and in M2, over six readings (docs/assumptions.md,
# "The network readings study", gives each with the sentence of the paper it reads):
#   total:       Eq. 13's total: null (concentrations sum to N) or 1 (Eq. 13 literally);
#   step:        Eq. 11's step h: 1 (as printed) or 0.1;
#   b:           b's scale: 80 (as printed) or 0.8 (b as a weight in per cent);
#   stimulation: Eq. 8: complement (1 - P[i, p], as printed) or paratope (P[i, p], the
#                idiotope matched to the paratope directly);
#   stall:       the stall antigens' success rule: moved or moved_clear;
#   marker:      the marker's success rule: marker_progress or marker_approach.
# 2^6 = 64 cells, 24 runs per maze each (12 generated paratopes x 2): 3072 runs.
# The choice is made by report.targets below (sweep_targets.csv, report.md), the procedure
# written in docs/assumptions.md and committed before any run of this study was read:
# hard constraints (completion, no lock-in, the stall effect), then the scaled distance to the
# paper's I_D numbers in both mazes. R1-R9, the table baseline and M1-mirror do not run here:
# they are the held-out results.
#   arbiter run examples/network-readings.yaml
# About 20 minutes on 2 cores; it resumes where it stopped.
name: network-readings
description: I_D in M1 and M2 over the idiotypic network's open readings (Eqs. 8, 11, 13) and two RL rules
seed: 2023
robot: pioneer3dx
time_limit: 1500

paratopes:
  G: {random: {count: 12, low: 0.50, high: 0.75, seed: 23}}

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05, step: 1.0, total: null,
                                     stimulation: complement}}

stages:
  - name: m1
    world: M1
    systems: [I_D]
    runs: {G*: 2}
  - name: m2
    world: M2
    systems: [I_D]
    runs: {G*: 2}

sweep:
  total: {path: systems.I_D.params.total, values: [null, 1]}
  step: {path: systems.I_D.params.step, values: [1.0, 0.1]}
  b: {path: systems.I_D.params.b, values: [80, 0.8]}
  stimulation: {path: systems.I_D.params.stimulation, values: [complement, paratope]}
  stall: {path: components.pioneer-rl.stall_rule, values: [moved, moved_clear]}
  marker: {path: components.pioneer-rl.marker_rule, values: [marker_progress, marker_approach]}

report:
  trajectories: 0
  traces: true                  # the lock-in diagnostic (arbiter analyze) reads them
  plots: false
  sweep_phi: stage
  targets:                      # I_D-only evidence: the paper's Table 5 and Sections 3 and 6
    system: I_D
    scale: spread               # each term over the metric's spread across the cells
    stages:
      m1:
        values: {T: 218, stalls: 21, idiotypic_difference_pct: 21, idiotypic_difference_stall_pct: 30}
        require: {completed_pct: [95, 100], lockins: [0, 0], stall_ratio: [1.3, 1000]}
      m2:
        values: {T: 339, stalls: 18, idiotypic_difference_pct: 17}
        require: {completed_pct: [90, 100], lockins: [0, 0]}
