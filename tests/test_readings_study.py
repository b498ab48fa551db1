"""The readings study of issue 17 (examples/rl-readings.yaml) and its choice procedure
(examples/choose_reading.py): the full file plans what the issue asks for; a reduced version
of the same file runs through the CLI and the procedure picks a feasible cell by its own rule."""
from __future__ import annotations

import csv
import importlib.util
import json
import math
from pathlib import Path

import pytest

from arbiter_core.cli import app as cli
from arbiter_core.experiments import load_experiment

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def chooser():
    spec = importlib.util.spec_from_file_location("choose_reading", EXAMPLES / "choose_reading.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_study_plans_the_issues_table():
    sw = load_experiment(EXAMPLES / "rl-readings.yaml")
    assert {a.name: list(a.values) for a in sw.axes} == {
        "fd": [0.25, 0.5, 0.75, 1.0], "object": ["grew", "grew_not_reversing", "grew_reverse_centre_only"],
        "step": [1.0, 0.1]}
    for cell in sw.cells:
        assert list(cell.systems) == ["I_D"] and [s.world for s in cell.stages] == ["M1"]
        assert sum(cell.stages[0].runs.values()) >= 12
    assert sw.cells[5].components["pioneer-rl"]["rules"]["open"] == {"rule": "distance", "forward_distance": 0.25}


def test_the_reduced_study_runs_and_the_procedure_chooses_by_its_rule(tmp_path):
    out = tmp_path / "readings"
    assert cli.main(["run", str(EXAMPLES / "rl-readings.yaml"), "--out", str(out), "--workers", "1",
                     "--set", "time_limit=60", "--set", "report.plots=false", "--set", "stages.0.runs={G0: 1, G1: 1}",
                     "--set", "sweep.fd.values=[0.25, 0.75]", "--set", "sweep.object.values=[grew_reverse_centre_only]",
                     "--set", "sweep.step.values=[0.1]"]) == 0
    mod = chooser()
    axes, cells = mod.load_cells(out)
    assert axes == ["fd", "object", "step"] and len(cells) == 2
    rows, scales = mod.score_cells(axes, cells)
    for r in rows:                              # the distance is the sum of its scaled terms
        assert r["distance"] == pytest.approx(sum(r[f"term_{m}"] for m in mod.TARGETS))
        term = abs(r["T"] - 218) / scales["T"]["scale"]
        assert r["term_T"] == pytest.approx(term)
    for m, s in scales.items():
        assert s["scale"] == max(s["spread"], s["se_floor"], 1e-12)
    assert [r["feasible"] for r in rows] == sorted((r["feasible"] for r in rows), reverse=True)
    mod.main([str(out)])
    choice = json.loads((out / "readings_choice.json").read_text())
    with open(out / "readings_choice.csv", newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 2
    assert choice["chosen"] is None or choice["chosen"]["feasible"]


def test_the_procedure_on_hand_made_cells():
    mod = chooser()
    def rec(cell, T, done, stalls=21, mu=0.21, stall=0.31):
        return {"system": "I_D", "cell": cell, "T": T, "completed": done, "stalls": stalls, "mu_rate": mu,
                "idiotypic_difference_stall": stall}
    a, b, c = {"fd": 0.25}, {"fd": 0.75}, {"fd": 1.0}
    cells = {("0.25",): [rec(a, 218, True), rec(a, 218, False)],          # on target, 50 % complete
             ("0.75",): [rec(b, 300, True), rec(b, 320, True)],
             ("1.0",): [rec(c, 400, True), rec(c, 420, True, mu=0.3)]}
    rows, scales = mod.score_cells(["fd"], cells)
    assert [r["fd"] for r in rows] == [0.75, 1.0, 0.25]                   # infeasible last, however close
    assert rows[-1]["feasible"] is False and rows[0]["feasible"] and math.isfinite(rows[0]["distance"])


def run_reduced(tmp_path, name, *overrides):
    out = tmp_path / name
    args = ["run", str(EXAMPLES / f"{name}.yaml"), "--out", str(out), "--workers", "1",
            "--set", "time_limit=20", "--set", "report.plots=false"]
    for o in overrides:
        args += ["--set", o]
    assert cli.main(args) == 0
    return json.loads((out / "summary.json").read_text())


def test_the_paper_file_reduced_keeps_hand_a_labelled_baseline(tmp_path, capsys):
    summary = run_reduced(tmp_path, "paper", "stages.0.runs={D1: 1}", "stages.1.runs={D1: 1}")
    m1 = [(r["system"], r["baseline"]) for r in summary["table5"] if r["world"] == "M1"]
    m2 = [r["system"] for r in summary["table5"] if r["world"] == "M2"]
    assert m1 == [(f"R{i}" if i else "I_D", False) for i in range(10)] + [("HAND", True)]
    assert len(m2) == 3 and m2[0] == "I_D" and m2[1] in {f"R{i}" for i in range(1, 10)} and m2[2] == "HAND"
    assert "HAND (baseline)" in (tmp_path / "paper" / "table5.md").read_text()
    capsys.readouterr()


def test_the_generalisation_file_reduced_runs_in_the_mirror(tmp_path, capsys):
    summary = run_reduced(tmp_path, "generalisation", "stages.0.runs={D1: 1}")
    assert {r["world"] for r in summary["table5"]} == {"M1-mirror"}
    assert [r["system"] for r in summary["table5"]][-1] == "HAND"
    capsys.readouterr()
