"""The readings study (examples/rl-readings.yaml) and its choice procedure
(the file's report.targets: scale spread, completion required): the full file plans the study's
grid; a reduced version of the same file runs through the CLI and the engine picks
a feasible cell by the procedure's rule."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from arbiter_core.cli import app as cli
from arbiter_core.experiments import load_experiment
from arbiter_core.results.sweep_rank import target_distances

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TARGETS = {"T": 218.0, "stalls": 21.0, "idiotypic_difference_pct": 21.0, "idiotypic_difference_stall_pct": 31.0}


def test_the_study_plans_its_grid_of_readings():
    sw = load_experiment(EXAMPLES / "rl-readings.yaml")
    assert {a.name: list(a.values) for a in sw.axes} == {
        "fd": [0.25, 0.5, 0.75, 1.0], "object": ["grew", "grew_not_reversing", "grew_reverse_centre_only"],
        "step": [1.0, 0.1]}
    for cell in sw.cells:
        assert list(cell.systems) == ["I_D"] and [s.world for s in cell.stages] == ["M1"]
        assert sum(cell.stages[0].runs.values()) >= 12
    assert sw.cells[5].components["pioneer-rl"]["rules"]["open"] == {"rule": "distance", "forward_distance": 0.25}


def test_the_procedure_is_the_files_targets():
    sw = load_experiment(EXAMPLES / "rl-readings.yaml")
    assert sw.cells[0].report["targets"] == {"system": "I_D", "stage": "m1", "values": TARGETS, "scale": "spread",
                                             "require": {"completed_pct": [90.0, 100.0]}}


def test_the_reduced_study_runs_and_the_procedure_chooses_by_its_rule(tmp_path):
    out = tmp_path / "readings"
    assert cli.main(["run", str(EXAMPLES / "rl-readings.yaml"), "--out", str(out), "--workers", "1",
                     "--set", "time_limit=60", "--set", "report.plots=false", "--set", "stages.0.runs={G0: 1, G1: 1}",
                     "--set", "sweep.fd.values=[0.25, 0.75]", "--set", "sweep.object.values=[grew_reverse_centre_only]",
                     "--set", "sweep.step.values=[0.1]"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["target_distances"]
    with open(out / "sweep_targets.csv", newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 2 == len(rows)
    means = {m: [r[m] for r in rows] for m in TARGETS}
    for r in rows:
        assert r["feasible"] == (r_done(summary, r) >= 90)
    assert [r["feasible"] for r in rows] == sorted((r["feasible"] for r in rows), reverse=True)
    assert set(means) == set(TARGETS)


def r_done(summary, row):
    """The completion of a target row, from the sweep's own rows."""
    return next(s["completed_pct"] for s in summary["rows"] if s["fd"] == row["fd"] and s["system"] == "I_D")


def test_the_procedure_on_hand_made_cells():
    rows = [{"fd": fd, "stage": "m1", "system": "I_D", "completed_pct": done, "T": T, "stalls": 21.0,
             "idiotypic_difference_pct": mu, "idiotypic_difference_stall_pct": 31.0}
            for fd, done, T, mu in ((0.25, 50.0, 218.0, 21.0), (0.75, 100.0, 310.0, 21.0), (1.0, 100.0, 410.0, 25.0))]
    samples = [{"T": [T - 10, T + 10]} for T in (218, 310, 410)]
    targets = {"system": "I_D", "values": TARGETS, "scale": "spread", "require": {"completed_pct": [90, 100]}}
    out = target_distances(["fd"], rows, targets, samples)
    assert [r["fd"] for r in out] == [0.75, 1.0, 0.25]                    # infeasible last, however close
    assert out[-1]["feasible"] is False and out[0]["feasible"] and math.isfinite(out[0]["distance"])
    assert out[-1]["distance"] == 0.0
    assert out[0]["distance"] == pytest.approx(92 / np.std([218, 310, 410], ddof=1))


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
