# Stage 1 of the paper's protocol (examples/paper.yaml) from ten generated initial
# paratopes instead of D1 and D2, three runs from each: 30 runs per system, with the
# 95 % intervals of Table 5 and the Holm-corrected levels of Table 6 showing what
# that many runs can resolve. G0..G9 are 16 x 8, uniform in [0.50, 0.75] (the range
# of the paper's D1-D3), reproducible from their seed. Run it with:
#   arbiter run examples/paratopes-many.yaml
# The format is documented in docs/experiments.md ("Generated paratopes", "Uncertainty").
name: paratopes-many
description: I_D and R1-R9 in M1 from ten generated initial paratopes
seed: 2010
robot: pioneer3dx
time_limit: 1500

paratopes:
  G: {random: {count: 10, low: 0.50, high: 0.75, seed: 1}}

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
reference: I_D

stages:
  - name: m1
    world: M1
    systems: [I_D, R1, R2, R3, R4, R5, R6, R7, R8, R9]
    runs: {G*: 3}

report: {trajectories: 3, traces: true, plots: true, confidence: 0.95, bootstrap: 2000}
