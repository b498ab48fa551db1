"""examples/future-work.yaml (the paper's future work): a reduced version of the same file runs and writes
its outputs, and `arbiter analyze` reads them; the full file keeps 10 x 3 runs per system."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from arbiter_core.cli import app as cli
from arbiter_core.experiments import load_experiment
from arbiter_core.experiments.output import RUNS_FILE, read_runs

FILE = Path(__file__).resolve().parents[1] / "examples" / "future-work.yaml"
SYSTEMS_M1 = {"I_D", "R8", "MEM", "MEM-no-memory", "MEM-no-weighting", "MEM-no-rates", "MEM-no-similarity"}


def reduced(text: str) -> str:
    """The same study with one generated paratope, one run each and 40 s episodes, in-process."""
    for old, new in (("count: 20", "count: 1"), ("{G*: 3}", "{G*: 1}"), ("time_limit: 1500", "time_limit: 40"),
                     ("executor: {kind: local}", "executor: {kind: local, workers: 1}"),
                     ("trajectories: 3", "trajectories: 0"), ("plots: true", "plots: false")):
        assert old in text, old
        text = text.replace(old, new)
    return text


def test_full_file_has_at_least_ten_by_three_runs_per_system():
    exp = load_experiment(FILE)
    m1, m2 = exp.stages
    assert set(m1.systems) == SYSTEMS_M1 and set(m2.systems) == {"I_D", "R8", "MEM"}
    for stage in exp.stages:
        assert len(stage.runs) >= 10 and all(n >= 3 for n in stage.runs.values())
    ablations = {k: exp.systems[k].params for k in SYSTEMS_M1 if k.startswith("MEM-")}
    assert ablations == {"MEM-no-memory": {"memory": False}, "MEM-no-weighting": {"weighted": False},
                         "MEM-no-rates": {"rates": False, "mu": 0.058}, "MEM-no-similarity": {"similar": 0}}


def test_reduced_study_runs_and_is_analyzed(tmp_path, capsys):
    cfg = tmp_path / "future-work.yaml"
    cfg.write_text(reduced(FILE.read_text(encoding="utf-8")), encoding="utf-8")
    out = tmp_path / "out"
    assert cli.main(["run", str(cfg), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    rows = {(r["world"], r["system"]) for r in summary["table5"]}
    assert rows == {("M1", s) for s in SYSTEMS_M1} | {("M2", s) for s in ("I_D", "R8", "MEM")}
    assert cli.main(["analyze", str(out), "--no-plots"]) == 0
    groups = json.loads((out / "analysis.json").read_text())["groups"]
    assert {(g["world"], g["system"]) for g in groups} == rows
    # one run per system and world: analyze's overall difference rate is the run's mu rate (Table 5's mu)
    recs = {(r["world"], r["system"]): r for r in read_runs(out / RUNS_FILE)}
    t5 = {(r["world"], r["system"]): r for r in summary["table5"]}
    for g in groups:
        key = (g["world"], g["system"])
        assert g["runs"] == 1 and g["iterations"] == recs[key]["iterations"]
        assert g["difference_rates"]["all"]["rate"] == pytest.approx(recs[key]["mu_rate"])
        assert t5[key]["mu_pct"] == pytest.approx(100 * recs[key]["mu_rate"])
    capsys.readouterr()
