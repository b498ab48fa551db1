# Ref. [3]'s {b, k1} map (docs/findings.md, study 1). The paper (Section 2) reports from [3]
# that with k2 = 0.05 the idiotypic robot performs best for b in about 40-160 and k1 in
# 0.575-0.650, where alpha != beta (an idiotypic difference) about 20 % of the time.
# Under Eq. 11 as printed (step 1) b hardly matters (docs/assumptions.md); the
# third axis, Eq. 11's step h, asks whether a smaller integration step gives [3]'s map:
#   C(t+1) = C(t) + h (b S_g(t) - k2 C(t));
# the fourth, the sum the concentrations are rescaled to after Eq. 13 (null: N, as
# Section 3 reads; 1: Eq. 13 literally).
# 3 x 2 x 7 x 8 = 336 cells, I_D in M1, 6 runs each (3 from D1, 3 from D2): 2016 runs.
# phi is pooled over all cells (report.sweep_phi: stage), so F compares across cells.
#   arbiter run examples/ref3-bk1.yaml        # results/ref3-bk1/sweep.csv, plots/sweep_*.png
# About 8 minutes on 2 cores; --scheduler tcp://HOST:8786 runs it on a Dask cluster.
name: ref3-bk1
description: I_D in M1 over ref. [3]'s {b, k1} space, for three step sizes of Eq. 11 and two scales of Eq. 13
seed: 2007
robot: pioneer3dx
time_limit: 1500                # s, as in examples/paper.yaml

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05, step: 1.0, total: null}}

stages:
  - name: m1
    world: M1
    systems: [I_D]
    runs: {D1: 3, D2: 3}

sweep:
  total: {path: systems.I_D.params.total, values: [null, 1]}
  step: {path: systems.I_D.params.step, values: [1.0, 0.1, 0.01]}
  b: {path: systems.I_D.params.b, values: [10, 20, 40, 80, 160, 320, 640]}
  k1: {path: systems.I_D.params.k1, values: [0.5, 0.55, 0.575, 0.6, 0.65, 0.7, 0.8, 1.0]}

report:
  trajectories: 0
  traces: false
  plots: true
  sweep_phi: stage                  # one phi over all cells, so F compares across them
  sweep_plot_axes: [b, k1]          # heat maps of b x k1, a panel per (total, step)
  sweep_region: {b: [40, 160], k1: [0.575, 0.65]}   # ref. [3]'s best region, against the rest
