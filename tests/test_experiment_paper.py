"""End to end on the real components: the maze worlds, the Pioneer robot, I_D and R1-R9.

Skipped until the simulator (worlds M1, M2) and the robot (pioneer3dx) are registered.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import RUNS_FILE, load_experiment, read_runs, run_experiment
from arbiter_core.views.report import build_report

ROOT = Path(__file__).resolve().parents[1]

TINY = """\
name: tiny-paper
seed: 11
robot: pioneer3dx
time_limit: 40
systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
  R8: {arbiter: R8}
  R1: {arbiter: R1}
stages:
  - name: m1
    world: M1
    systems: [I_D, R8]
    runs: {D1: 1, D2: 1}
  - name: m2
    world: M2
    systems: [I_D, {best: [R8], in: m1}]
    runs: {D1: 1, D3: 1}
report: {trajectories: 1}
"""


def content(out: Path) -> dict:
    return {r["run_id"]: {k: v for k, v in r.items() if k != "wall_time"} for r in read_runs(out / RUNS_FILE)}


def test_paper_yaml_validates_against_the_real_registry():
    exp = load_experiment(ROOT / "examples" / "paper.yaml")
    assert exp.total_runs == 168 and exp.baselines == frozenset({"HAND"})
    assert len(exp.antibodies) == 16 and len(exp.antigens) == 8
    assert exp.uses_concentrations["I_D"] and not exp.uses_concentrations["R8"]


@pytest.fixture(scope="module")
def tiny_local(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("paper")
    (tmp / "tiny.yaml").write_text(TINY)
    exp = load_experiment(tmp / "tiny.yaml")
    out = tmp / "local"
    summary = run_experiment(exp, out, executor=ExecutorSettings(workers=2), progress=False, log=lambda m: None, report=build_report)
    return tmp, exp, out, summary


def test_tiny_protocol_local(tiny_local):
    tmp, exp, out, summary = tiny_local
    recs = read_runs(out / RUNS_FILE)
    assert len(recs) == 8
    assert all(r["T"] <= 40.0 + 1e-9 for r in recs)
    assert [(r["stage"], r["system"]) for r in summary["table5"]] == [
        ("m1", "I_D"), ("m1", "R8"), ("m2", "I_D"), ("m2", "R8")]
    for name in ("plots/world_m1.png", "plots/world_m2.png", "plots/F_boxplot.png",
                 "plots/antibody_usage.png", "plots/concentrations.png"):
        assert (out / name).is_file(), name


def test_tiny_protocol_dask_matches_local(tiny_local):
    distributed = pytest.importorskip("distributed")
    tmp, exp, out, _ = tiny_local
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None,
                                  host="127.0.0.1", protocol="tcp://") as cluster:
        dout = tmp / "dask"
        run_experiment(exp, dout, executor=ExecutorSettings(kind="dask", address=cluster.scheduler_address),
                       progress=False, log=lambda m: None)
    assert content(dout) == content(out)


def test_every_example_experiment_validates():
    """Each shipped experiment YAML (examples/*.yaml) passes validation against the real registry."""
    configs = sorted((ROOT / "examples").glob("*.yaml"))
    assert configs
    for path in configs:
        exp = load_experiment(path)
        assert exp.total_runs > 0, path
