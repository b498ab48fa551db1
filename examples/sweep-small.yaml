# A small sweep: the idiotypic system I_D in maze world M1 for every combination of
# b (Eqs. 10-11) and k1 (Eq. 9), 2 x 2 = 4 cells, 6 runs each (3 from D1, 3 from D2).
# Each cell is validated, planned and scored as an experiment of its own (phi and F
# from that cell's runs, Eqs. 16-17); all cells' runs share one executor and one
# output directory. Run it (about ten seconds on 2 cores) with:
#   arbiter run examples/sweep-small.yaml          # results/sweep-small/sweep.csv, plots/sweep_*.png
# Reduce it from the command line, e.g. --set time_limit=60 --set 'stages.0.runs={D1: 1}'.
# The format is documented in docs/experiments.md ("Sweeps").
name: sweep-small
description: I_D in M1 over b and k1 (a 2 x 2 sweep)
seed: 2010
robot: pioneer3dx
time_limit: 1500                # s, as in examples/paper.yaml; T of a run that does not finish

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}

stages:
  - name: m1
    world: M1
    systems: [I_D]
    runs: {D1: 3, D2: 3}

sweep:
  b: {path: systems.I_D.params.b, values: [10, 80]}
  k1: {path: systems.I_D.params.k1, values: [0.575, 0.65]}

report: {trajectories: 2, traces: true, plots: true}
