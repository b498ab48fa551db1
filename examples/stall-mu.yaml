# The optimal stall mu rate (docs/findings.md, study 2; the paper's Section 6 asks for it).
# A probabilistic system of the R7-R9 family: alpha, or with probability mu one of the
# 2nd / 3rd / 4th best antibodies by S1 (Eq. 6) weighted 2 : 1 : 1; mu is the stall rate
# when the current or the previous dominant antigen is 5 or 6 (stalled, blocked behind),
# the free rate otherwise. R7 is (33 %, 15 %), R8 (50 %, 13 %), R9 (75 %, 2 %).
# Stall mu in {0, 10, 20, 33, 50, 75, 90, 100} % x free mu in {13, 2} %: 16 cells, in M1,
# 3 runs from each of 20 generated paratopes per cell (60 runs, 960 in all).
# phi is pooled over all cells (report.sweep_phi: stage), so F compares across cells.
#   arbiter run examples/stall-mu.yaml        # results/stall-mu/sweep.csv, plots/sweep_*.png
# About 4 minutes on 2 cores; --scheduler tcp://HOST:8786 runs it on a Dask cluster.
name: stall-mu
description: The R7-R9 family over its stall mu rate, at free mu 13 % and 2 %, in M1
seed: 2027
robot: pioneer3dx
time_limit: 1500

paratopes:
  G: {random: {count: 20, low: 0.50, high: 0.75, seed: 27}}

systems:
  S:
    arbiter: probabilistic
    params:
      condition: stall
      stall_antigens: [5, 6]
      cases:
        stalled: {mu: 0.5, ranks: [2, 1, 1]}
        free: {mu: 0.13, ranks: [2, 1, 1]}

stages:
  - name: m1
    world: M1
    systems: [S]
    runs: {G*: 3}

sweep:
  free_mu: {path: systems.S.params.cases.free.mu, values: [0.13, 0.02]}
  stall_mu: {path: systems.S.params.cases.stalled.mu, values: [0, 0.1, 0.2, 0.33, 0.5, 0.75, 0.9, 1.0]}

report: {trajectories: 0, traces: false, plots: true, sweep_phi: stage, sweep_plot_axes: [stall_mu]}
