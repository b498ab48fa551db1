"""Reliability of long studies: a sweep killed with SIGKILL and rerun ends with every
run exactly once; a Dask worker killed mid-sweep (a real LocalCluster on loopback,
worker processes) is survived with nothing lost or duplicated, and both give the
records of an uninterrupted in-process run."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import experiment_fakes as fakes
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import load_experiment
from arbiter_core.experiments import run_experiment
from arbiter_core.experiments.output import RUNS_FILE, read_runs

# 2 cells x (s1: 3 systems x 2 runs, s2: I_D and s1's best x 2 runs) = 20 runs
SWEEP = fakes.CONFIG.replace("runs: {D1: 2, D2: 2}", "runs: {D1: 2}").replace("runs: {D1: 2, D3: 2}", "runs: {D3: 2}") + """\
sweep:
  b: {path: systems.I_D.params.b, values: [10, 80]}
"""
# the same sweep, each physics step slowed down so it can be interrupted (results unchanged)
SLOW = fakes.slowed(SWEEP, 0.001)
TOTAL = 20


def write(tmp_path: Path, text: str, name: str) -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def content(out: Path) -> dict[str, dict]:
    """runs.jsonl by run id, without the wall time; asserts one line per run."""
    lines = (out / RUNS_FILE).read_text().splitlines()
    recs = read_runs(out / RUNS_FILE)
    assert len(lines) == len(recs) == len({r["run_id"] for r in recs})
    return {r["run_id"]: {k: v for k, v in r.items() if k != "wall_time"} for r in recs}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ref")
    out = tmp / "out"
    run_experiment(load_experiment(write(tmp, SWEEP, "sweep.yaml")), out, executor=ExecutorSettings(workers=1), progress=False,
                   log=lambda m: None)
    ref = content(out)
    assert len(ref) == TOTAL
    return ref


@pytest.mark.slow
def test_sweep_killed_with_sigkill_and_rerun_has_every_run_once(tmp_path, reference):
    cfg = write(tmp_path, SLOW, "slow.yaml")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "arbiter_core.cli", "run", str(cfg), "--out", str(out), "--workers", "2",
           "--no-report"]
    fakes.kill_run_after(cmd, out, 4)
    before = {r["run_id"]: r for r in read_runs(out / RUNS_FILE)}
    assert 4 <= len(before) < TOTAL
    done = subprocess.run(cmd, env=fakes.cli_env(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    after = content(out)
    assert set(after) == set(reference)          # every planned run, each exactly once
    assert after == reference                    # with the outcomes of an uninterrupted run
    for rid, r in before.items():                # what was written before the kill is kept
        assert {k: v for k, v in r.items() if k != "wall_time"} == after[rid]
    assert all(r["cell"] in ({"b": 10}, {"b": 80}) for r in after.values())


@pytest.mark.slow
def test_dask_worker_killed_mid_sweep_loses_and_duplicates_nothing(tmp_path, reference, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setenv("PYTHONPATH", fakes.cli_env()["PYTHONPATH"])
    sweep = load_experiment(write(tmp_path, SLOW, "slow.yaml"))
    out = tmp_path / "out"
    assert fakes.run_on_dask_killing_a_worker(sweep, out), "the worker was not killed"
    got = content(out)
    assert set(got) == set(reference)  # content() asserted one line per run: nothing duplicated
    assert got == reference
