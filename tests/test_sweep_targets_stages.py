"""report.targets with one set of targets per stage (``stages:``): the distances add up over
the stages, every stage's requirements must hold, and the failed ones are named; with a
real sweep run end to end on the fake robot."""
from __future__ import annotations

import csv
import re

import numpy as np
import pytest

import experiment_fakes as fakes
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import ConfigError, parse_experiment, run_experiment
from arbiter_core.results.sweep_rank import failures_by_axis, requirement_failures, target_columns, target_distances
from arbiter_core.views.report import build_report

TWO = {"system": "I", "scale": "spread", "stages": {
    "a": {"values": {"T": 200.0}, "require": {"completed_pct": [90, 100]}},
    "b": {"values": {"T": 300.0, "stalls": 10.0}, "require": {"lockins": [0, 0]}}}}


def rows():
    out = []
    for x, Ta, Tb, Sb, done, locks in ((1, 210.0, 310.0, 12.0, 100.0, 0), (2, 260.0, 330.0, 11.0, 95.0, 0),
                                       (3, 200.0, 300.0, 10.0, 80.0, 0), (4, 205.0, 305.0, 10.0, 100.0, 2)):
        out.append({"x": x, "stage": "a", "system": "I", "T": Ta, "completed_pct": done, "stalls": 1.0})
        out.append({"x": x, "stage": "b", "system": "I", "T": Tb, "stalls": Sb, "lockins": locks})
        out.append({"x": x, "stage": "a", "system": "other", "T": 1.0, "completed_pct": 100.0})
    return out


def test_stage_distances_add_up_and_every_stage_must_be_feasible():
    out = target_distances(["x"], rows(), TWO)
    sa = np.std([210, 260, 200, 205], ddof=1)
    sbT, sbS = np.std([310, 330, 300, 305], ddof=1), np.std([12, 11, 10, 10], ddof=1)
    assert [r["x"] for r in out] == [1, 2, 3, 4]                # feasible first; 3 is on target but infeasible
    assert [r["feasible"] for r in out] == [True, True, False, False]
    assert out[0]["distance"] == pytest.approx(10 / sa + 10 / sbT + 2 / sbS)
    assert out[0]["a.distance"] == pytest.approx(10 / sa) and out[0]["b.T"] == 310.0
    assert out[2]["distance"] == 0.0
    assert out[2]["failed"] == "a.completed_pct" and out[3]["failed"] == "b.lockins" and out[0]["failed"] == ""
    assert [r["rank"] for r in out] == [1, 2, 3, 4]
    assert target_columns(TWO) == ["rank", "system", "feasible", "failed", "distance", "a.distance", "a.T",
                                   "a.completed_pct", "b.distance", "b.T", "b.stalls", "b.lockins"]


def test_a_cell_missing_a_stage_is_infeasible():
    partial = [r for r in rows() if not (r["x"] == 1 and r["stage"] == "b")]
    out = target_distances(["x"], partial, TWO)
    last = out[-1]
    assert last["x"] == 1 and not last["feasible"] and last["distance"] == float("inf")
    assert "missing stage" in last["failed"]


SWEEP = fakes.CONFIG.replace("report: {plots: false}\n", "") + """\
sweep:
  b: {path: systems.I_D.params.b, values: [10, 80]}
report:
  plots: false
  targets:
    system: I_D
    scale: spread
    stages:
      s1: {values: {T: 5, stalls: 1}, require: {completed_pct: [0, 100], lockins: [0, 0]}}
      s2: {values: {T: 3}, require: {stall_ratio: [0, 100]}}
"""


def test_a_sweep_with_stage_targets_writes_one_row_per_cell(tmp_path):
    sw = parse_experiment(SWEEP, overrides=["stages.0.runs={D1: 2}", "stages.1.runs={D1: 2}"])
    assert sw.cells[0].report["targets"]["stages"]["s2"] == {"values": {"T": 3.0},
                                                             "require": {"stall_ratio": [0.0, 100.0]}}
    out = tmp_path / "out"
    run_experiment(sw, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    with open(out / "sweep_targets.csv", newline="") as fh:
        got = list(csv.DictReader(fh))
    assert sorted(r["b"] for r in got) == ["10", "80"]
    assert list(got[0])[:6] == ["b", "rank", "system", "feasible", "failed", "distance"]
    for r in got:
        assert float(r["distance"]) == pytest.approx(float(r["s1.distance"]) + float(r["s2.distance"]))
    text = (out / "report.md").read_text()
    assert "in stage s1: targets T = 5, stalls = 1; feasible: completed_pct in [0, 100], lockins in [0, 0]" in text
    assert "added over the stages" in text


@pytest.mark.parametrize("targets, words", [
    ("{system: I_D, stages: {s1: {values: {T: 1}}}, values: {T: 1}}", "report.targets.values: not beside 'stages'"),
    ("{system: I_D, stages: {nope: {values: {T: 1}}}}", "report.targets.stages.nope: unknown stage 'nope'"),
    ("{system: I_D, stages: {s1: {require: {T: [0, 1]}}}}", "report.targets.stages.s1: missing required key 'values'"),
    ("{system: I_D, stages: {s1: {values: {speed: 1}}}}", "report.targets.stages.s1.values.speed: unknown metric"),
    ("{system: I_D, stages: {s1: {values: {T: 1}, require: {lockins: [1, 0]}}}}",
     "report.targets.stages.s1.require.lockins: expected low <= high"),
    ("{system: I_D, stages: {}}", "report.targets.stages: expected a mapping of stage name"),
    ("{system: I_D}", "report.targets: missing required key 'values' (or 'stages'"),
])
def test_bad_stage_targets_are_one_line_errors(targets, words):
    text = fakes.CONFIG.replace("report: {plots: false}\n", "") + (
        "sweep:\n  b: {path: systems.I_D.params.b, values: [10, 80]}\n" f"report:\n  targets: {targets}\n")
    with pytest.raises(ConfigError, match=re.escape(words)):
        parse_experiment(text)


def test_requirement_failures_count_cells_per_requirement_and_axis_value():
    targets = {"system": "A", "stages": {"s1": {"values": {"T": 1}, "require": {"completed_pct": [90, 100]}},
                                          "s2": {"values": {"T": 1}, "require": {"lockins": [0, 0]}}}}
    rows = [{"x": 1, "feasible": False, "s1.completed_pct": 80.0, "s2.lockins": 0},
            {"x": 2, "feasible": False, "s1.completed_pct": 85.0, "s2.lockins": 3},
            {"x": 2, "feasible": True, "s1.completed_pct": 95.0, "s2.lockins": 0},
            {"x": 1, "feasible": False, "s1.completed_pct": None, "s2.lockins": 1}]
    got = {r["requirement"]: r for r in requirement_failures(rows, targets)}
    assert got["s1.completed_pct"]["failing"] == 3 and got["s1.completed_pct"]["closest"] == 95.0
    assert got["s2.lockins"]["failing"] == 2 and got["s2.lockins"]["closest"] == 0
    rows[2]["s1.completed_pct"] = 89.0                               # nobody meets it: the nearest miss
    assert requirement_failures(rows, targets)[0]["closest"] == 89.0
    by = {(r["axis"], r["value"]): r for r in failures_by_axis(["x"], rows, targets)}
    assert by[("x", "1")] == {"axis": "x", "value": "1", "cells": 2, "feasible": 0, "s1.completed_pct": 2,
                              "s2.lockins": 1}
    assert by[("x", "2")]["feasible"] == 1 and by[("x", "2")]["s1.completed_pct"] == 2
