# The softmax arbiter of this plugin against the paper's idiotypic system, in M1,
# with the paper's protocol for that stage (12 runs per system: 6 from D1, 6 from D2).
#
#   pip install examples/plugin-template        # once: registers the `softmax` arbiter
#   arbiter validate examples/plugin-template/softmax-vs-idiotypic.yaml
#   arbiter run examples/plugin-template/softmax-vs-idiotypic.yaml
#
# Results go to results/softmax-vs-idiotypic/ (runs.jsonl, Tables 5 and 6, plots);
# Table 6 tests each system against the reference, I_D. The format is docs/experiments.md.
name: softmax-vs-idiotypic
description: A softmax over S1 (two temperatures) against the idiotypic network I_D in M1.
seed: 2010
robot: pioneer3dx
time_limit: 1500           # seconds, as examples/paper.yaml (the paper gives no limit)

systems:
  I_D:
    arbiter: idiotypic
    params: {b: 80, k1: 0.65, k2: 0.05}
  softmax:
    arbiter: softmax       # registered by this plugin
    params: {temperature: 0.1}
  softmax-hot:
    arbiter: softmax
    params: {temperature: 0.5}
reference: I_D

stages:
  - name: m1
    world: M1
    systems: [I_D, softmax, softmax-hot]
    runs: {D1: 6, D2: 6}
