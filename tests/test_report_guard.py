"""``arbiter report`` rebuilds a directory only from what the run recorded, and only when no run
is writing it: without ``experiment.json`` (the reference, baselines and stages) or under a held
lock it refuses in one line, exit 2, and leaves every file as it was."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.cli import app as cli
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.experiments.output import META_FILE, OutputLock

CONFIG = """\
name: guard
seed: 7
robot: fakebot
plugins: [experiment_fakes]
time_limit: 5
systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
  FR1: {arbiter: fake-random, params: {p: 0.2}}
  HAND: {arbiter: table}
stages:
  - {name: s1, world: fake-line, systems: [I_D, FR1, HAND], runs: {D1: 3}}
report: {plots: false}
"""


def snapshot(out: Path) -> dict[str, tuple[bytes, int]]:
    return {str(p.relative_to(out)): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(out.rglob("*")) if p.is_file()}


@pytest.fixture
def results(tmp_path):
    cfg = tmp_path / "guard.yaml"
    cfg.write_text(CONFIG)
    out = tmp_path / "out"
    run_experiment(load_experiment(cfg), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    return out


def one_line(err: str, *parts: str) -> None:
    assert re.match(r"arbiter report: error: ", err), err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for part in parts:
        assert part in err, err


def test_report_without_experiment_json_refuses_and_writes_nothing(results, capsys):
    assert cli.main(["report", str(results)]) == 0     # with it: the report is rebuilt
    capsys.readouterr()
    (results / META_FILE).unlink()
    before = snapshot(results)
    code = cli.main(["report", str(results), "--html"])
    _, err = capsys.readouterr()
    assert code == 2
    one_line(err, f"{results}: no {META_FILE}", "does not guess")
    assert snapshot(results) == before                 # summary, tables and report.md untouched


def test_report_refuses_while_a_run_holds_the_lock(results, capsys):
    lock = OutputLock(results).acquire()               # what a running 'arbiter run' holds
    try:
        before = snapshot(results)
        code = cli.main(["report", str(results)])
        _, err = capsys.readouterr()
    finally:
        lock.release()
    assert code == 2
    one_line(err, "an arbiter run", "is writing this directory")
    assert snapshot(results) == before
    assert cli.main(["report", str(results), "--no-plots"]) == 0   # once it has ended, it reports
