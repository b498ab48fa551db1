# The paper's future work (Section 6, items 1-4; docs/findings.md, study 6): does a probabilistic arbiter
# with (1) a use-memory, (2) a weighted choice by S1 and memory, (3) I_D's difference
# rates in stalls and when free and (4) a preference for alternatives similar to alpha
# close the gap to the idiotypic system I_D, or pass it? Which feature matters most?
#   stage 1: I_D, R8 (the paper's best probabilistic system), the full memory arbiter
#            MEM and its four ablations (one feature off each) in maze world M1;
#   stage 2: I_D, R8 and MEM in M2.
# Each system runs 3 times from each of 20 generated initial paratopes (60 runs per system,
# 600 in all). The memory arbiter's defaults come from `arbiter analyze` on
# examples/paper-first-rules.yaml, the first RL reading (docs/assumptions.md). Run it, then analyze it:
#   arbiter run examples/future-work.yaml && arbiter analyze results/future-work
name: future-work
description: Memory arbiter and its ablations against I_D and R8 (the paper's Section 6)
seed: 2026
robot: pioneer3dx
time_limit: 1500                # s, as in the paper protocol

paratopes:
  G: {random: {count: 20, low: 0.5, high: 0.75, seed: 1}}

systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
  R8: {arbiter: R8}
  MEM: {arbiter: memory}
  MEM-no-memory: {arbiter: memory, params: {memory: false}}
  MEM-no-weighting: {arbiter: memory, params: {weighted: false}}
  # one rate for stalls and free: I_D's overall difference rate in M1 (1798 of 30868 iterations)
  MEM-no-rates: {arbiter: memory, params: {rates: false, mu: 0.058}}
  MEM-no-similarity: {arbiter: memory, params: {similar: 0}}
reference: I_D

stages:
  - name: m1
    world: M1
    systems: [I_D, R8, MEM, MEM-no-memory, MEM-no-weighting, MEM-no-rates, MEM-no-similarity]
    runs: {G*: 3}
  - name: m2
    world: M2
    systems: [I_D, R8, MEM]
    runs: {G*: 3}

executor: {kind: local}
report: {trajectories: 3, traces: true, plots: true}
