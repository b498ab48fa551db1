"""A small real experiment (maze M1, the Pioneer, I_D and R1, two runs each of 150 s)
for the replay and HTML report tests."""
from __future__ import annotations

from pathlib import Path

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.views.report import build_report

CONFIG = """\
name: seeing
seed: 7
robot: pioneer3dx
time_limit: 150
systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
  R1: {arbiter: R1}
reference: I_D
stages:
  - name: m1
    world: M1
    systems: [I_D, R1]
    runs: {D1: 2}
report: {trajectories: 2}
"""


def make_run(tmp: Path) -> tuple[Path, dict]:
    """Run the experiment in-process under ``tmp``; return its output directory and summary."""
    cfg = tmp / "seeing.yaml"
    cfg.write_text(CONFIG, encoding="utf-8")
    out = tmp / "out"
    summary = run_experiment(load_experiment(cfg), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    return out, summary
