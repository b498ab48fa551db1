"""Replay, analyze and ``report --html`` on a sweep's output directory: each run is read
with its own cell's configuration (component parameters, delta), analyze groups by
cell, and the HTML page holds the rows of sweep.csv, the sweep plots and players."""
from __future__ import annotations

import csv
import io
import json
import re

import pytest

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.cli import app as cli
from arbiter_core.views.analysis import analyze
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.experiments.output import RUNS_FILE, read_runs, run_config
from arbiter_core.views.scene import load_run
from arbiter_core.experiments.sweep import cell_id
from arbiter_core.views.report import build_report

SWEEP = """\
name: seeing-sweep
seed: 11
robot: pioneer3dx
time_limit: 20
systems:
  I_D: {arbiter: idiotypic}
  R1: {arbiter: R1}
reference: I_D
stages:
  - {name: m1, world: M1, systems: [I_D, R1], runs: {D1: 1}}
sweep:
  fov: {path: components.camera.fov, values: [40.0, 90.0]}
  delta: {path: delta, values: [0.5, 1.0]}
report: {trajectories: 0, traces: true, plots: true}
"""


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sweep")
    cfg = tmp / "sweep.yaml"
    cfg.write_text(SWEEP, encoding="utf-8")
    out = tmp / "out"
    run_experiment(load_experiment(cfg), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    return out


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_run_config_is_the_cells_own(sweep_dir):
    meta = json.loads((sweep_dir / "experiment.json").read_text())
    for rec in read_runs(sweep_dir / RUNS_FILE):
        cfg = run_config(meta, rec)
        assert cfg["components"]["camera"]["fov"] == rec["cell"]["fov"]
        assert cfg["delta"] == rec["cell"]["delta"]
        assert cfg["stages"][0]["world"] == "M1" and cfg["name"] == "seeing-sweep"
    assert run_config({"config": {"name": "x", "delta": 0.5}}, {"run_id": "a"}) == {"name": "x", "delta": 0.5}


def test_a_cell_value_with_a_slash_is_matched_by_the_recorded_cell():
    cells = [{"id": "w=a", "cell": {"w": "a"}, "config": {"delta": 1}},
             {"id": "w=a/b", "cell": {"w": "a/b"}, "config": {"delta": 2}}]
    meta = {"config": {"name": "s", "sweep": [], "cells": cells}}
    assert run_config(meta, {"run_id": "w=a/b/m1/I_D/D1/0", "cell": {"w": "a/b"}})["delta"] == 2
    assert run_config(meta, {"run_id": "w=a/m1/I_D/D1/0", "cell": {"w": "a"}})["delta"] == 1
    assert run_config(meta, {"run_id": "w=a/b/m1/I_D/D1/0"})["delta"] == 2   # no cell recorded: longest id


def test_replay_reads_the_cells_sensors_and_delta(sweep_dir, tmp_path, capsys):
    for rec in read_runs(sweep_dir / RUNS_FILE):
        scene = load_run(sweep_dir, rec["run_id"])
        assert scene.camera.fov == rec["cell"]["fov"] and scene.delta == rec["cell"]["delta"]
    rid = read_runs(sweep_dir / RUNS_FILE)[0]["run_id"]
    gif = tmp_path / "cell.gif"
    code, out, err = run_cli(capsys, "replay", str(sweep_dir), rid, "-o", str(gif))
    assert code == 0, err
    assert gif.stat().st_size > 0


def test_analyze_keeps_the_cells_apart(sweep_dir, capsys):
    result = analyze(sweep_dir, plots=False)
    recs = read_runs(sweep_dir / RUNS_FILE)
    want = sorted((cell_id(r["cell"]), r["system"]) for r in recs)
    assert sorted((g["cell"], g["system"]) for g in result["groups"]) == want
    by_run = {(cell_id(r["cell"]), r["system"]): r for r in recs}
    for g in result["groups"]:
        assert g["runs"] == 1
        rec = by_run[(g["cell"], g["system"])]
        assert g["difference_rates"]["all"]["rate"] == pytest.approx(rec["mu_rate"])
        assert g["paratope_replay_max_error"] < 1e-4
    md = (sweep_dir / "analysis.md").read_text()
    assert "## I_D in M1, cell fov=40.0,delta=0.5 (1 runs" in md
    code, out, err = run_cli(capsys, "analyze", str(sweep_dir), "--no-plots")
    assert code == 0 and "M1 I_D [fov=90.0,delta=1.0]: 1 runs" in out


def test_report_html_of_a_sweep(sweep_dir, capsys):
    code, out, err = run_cli(capsys, "report", str(sweep_dir), "--html")
    assert code == 0, err
    assert "Sweep of 4 cells" in out and f"html report in {sweep_dir / 'report.html'}" in out
    page = (sweep_dir / "report.html").read_text(encoding="utf-8")
    table = re.search(r'<table id="sweep".*?</table>', page, re.S).group(0)
    head = re.findall(r'data-key="([^"]*)"', table)
    assert head[:5] == ["fov", "delta", "stage", "world", "system"] and "F" in head
    rows = list(csv.DictReader(io.StringIO((sweep_dir / "sweep.csv").read_text())))
    body = re.findall(r"<tr>(.*?)</tr>", table.split("<tbody>")[1], re.S)
    assert len(body) == len(rows) == 8
    t_col = head.index("T")
    for tr, row in zip(body, rows):
        values = re.findall(r'data-value="([^"]*)"', tr)
        assert values[:2] == [row["fov"], row["delta"]] and values[4] == row["system"]
        assert float(values[t_col]) == pytest.approx(float(row["T"]))
    assert 'alt="sweep_F"' in page                            # the sweep plots, embedded
    data = json.loads(re.search(r'id="arbiter-runs">(.*?)</script>', page, re.S).group(1))
    recs = read_runs(sweep_dir / RUNS_FILE)
    for system in ("I_D", "R1"):
        mine = sorted((r for r in recs if r["system"] == system), key=lambda r: (r["T"], r["run_id"]))
        shown = [r["id"] for r in data["runs"] if r["system"] == system]
        assert shown == [mine[0]["run_id"], mine[-1]["run_id"]]
    cells = {r["run_id"]: r["cell"] for r in recs}
    assert all(r["delta"] == cells[r["id"]]["delta"] for r in data["runs"])   # each run plays at its own delta
