"""The network readings study (examples/network-readings.yaml): its readings as options whose
defaults keep the equations as printed, the full file's grid and procedure, and a reduced
version of the same file through the CLI, whose engine applies the procedure."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import arbiter_core as ac
from arbiter_core import ArbiterInputError
from arbiter_core.cli import app as cli
from arbiter_core.experiments import load_experiment
from arbiter_core.immune import idiotypic_step
from arbiter_idiotypic import IdiotypicArbiter

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
M1 = {"T": 218.0, "stalls": 21.0, "idiotypic_difference_pct": 21.0, "idiotypic_difference_stall_pct": 30.0}
M2 = {"T": 339.0, "stalls": 18.0, "idiotypic_difference_pct": 17.0}


def test_the_paratope_reading_of_eq8_stimulates_by_p_itself():
    P = np.array([[0.9, 0.0], [0.2, 0.6], [0.7, 0.1]])
    I = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5]])
    C = np.array([1.0, 2.0, 0.5])
    pres = ac.Presentation({0, 1}, 0)                               # alpha = 0 (S1 = 1.8)
    net = ac.ImmuneNetwork(P, I, C)
    printed = idiotypic_step(net, pres, 80, 0.65, 0.05)
    direct = idiotypic_step(net, pres, 80, 0.65, 0.05, stimulation="paratope")
    cc = np.array([0.0, 2.0, 0.5])                                   # H_i C_i C_alpha
    assert printed.alpha == direct.alpha == 0
    np.testing.assert_allclose(printed.S3, (1 - P[:, 1]) * I[0, 1] * cc)   # I[alpha] = (0, 1)
    np.testing.assert_allclose(direct.S3, P[:, 1] * I[0, 1] * cc)
    np.testing.assert_array_equal(printed.S2, direct.S2)            # Eq. 7 is the same in both
    np.testing.assert_allclose(direct.Sg, direct.S1 - 0.65 * direct.S2 + direct.S3)


def test_the_arbiters_global_match_is_the_steps():
    rng = np.random.default_rng(4)
    for stimulation in ("complement", "paratope"):
        arb = IdiotypicArbiter(stimulation=stimulation, k1=0.7)
        P, C = rng.uniform(0, 1, (16, 8)), rng.uniform(0.2, 2, 16)
        net = ac.ImmuneNetwork(P, ac.TABLE3_IDIOTOPE, C)
        step = idiotypic_step(net, ac.Presentation({1, 3, 7}, 3), 80, 0.7, 0.05, stimulation=stimulation)
        got = arb.global_match(P, ac.TABLE3_IDIOTOPE, C, step.S1, step.alpha)
        for key in ("S2", "S3", "Sg"):
            np.testing.assert_array_equal(got[key], getattr(step, key))


def test_a_wrong_stimulation_is_a_one_line_error():
    with pytest.raises(ArbiterInputError, match=r"^stimulation: expected one of complement, paratope, got 'direct'"):
        IdiotypicArbiter(stimulation="direct")
    with pytest.raises(ArbiterInputError, match=r"^stimulation: "):
        idiotypic_step(ac.ImmuneNetwork(np.ones((2, 1)), np.zeros((2, 1))), ac.Presentation({0}, 0), 1, 1, 0,
                       stimulation="x")


def test_the_study_plans_its_64_cells_in_both_mazes():
    sw = load_experiment(EXAMPLES / "network-readings.yaml")
    assert {a.name: list(a.values) for a in sw.axes} == {
        "total": [None, 1], "step": [1.0, 0.1], "b": [80, 0.8], "stimulation": ["complement", "paratope"],
        "stall": ["moved", "moved_clear"], "marker": ["marker_progress", "marker_approach"]}
    assert len(sw.cells) == 64
    for cell in sw.cells:
        assert list(cell.systems) == ["I_D"] and [s.world for s in cell.stages] == ["M1", "M2"]
        assert [sum(s.runs.values()) for s in cell.stages] == [24, 24]
    first = sw.cells[0]
    assert first.systems["I_D"].params == {"b": 80, "k1": 0.65, "k2": 0.05, "step": 1.0, "total": None,
                                           "stimulation": "complement"}


def test_the_procedure_is_the_files_targets():
    t = load_experiment(EXAMPLES / "network-readings.yaml").cells[0].report["targets"]
    assert t == {"system": "I_D", "scale": "spread", "stages": {
        "m1": {"values": M1, "require": {"completed_pct": [95.0, 100.0], "lockins": [0.0, 0.0],
                                         "stall_ratio": [1.3, 1000.0]}},
        "m2": {"values": M2, "require": {"completed_pct": [90.0, 100.0], "lockins": [0.0, 0.0]}}}}


def test_the_reduced_study_runs_and_names_what_fails(tmp_path):
    out = tmp_path / "network"
    assert cli.main(["run", str(EXAMPLES / "network-readings.yaml"), "--out", str(out), "--workers", "1",
                     "--set", "time_limit=30", "--set", "stages.0.runs={G0: 1}", "--set", "stages.1.runs={G0: 1}",
                     "--set", "sweep.total.values=[null]", "--set", "sweep.step.values=[1.0]",
                     "--set", "sweep.b.values=[80]", "--set", "sweep.stall.values=[moved_clear]",
                     "--set", "sweep.marker.values=[marker_approach]"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["target_distances"]
    assert sorted(r["stimulation"] for r in rows) == ["complement", "paratope"]
    for r in rows:                                                  # 30 s: nothing completes
        assert not r["feasible"] and "m1.completed_pct" in r["failed"] and "m2.completed_pct" in r["failed"]
        assert r["m1.lockins"] is not None and r["distance"] == pytest.approx(r["m1.distance"] + r["m2.distance"])
    with open(out / "sweep_targets.csv", newline="") as fh:
        head = next(csv.reader(fh))
    assert head[:8] == ["total", "step", "b", "stimulation", "stall", "marker", "rank", "system"]
    records = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert len(records) == 4 and all(r["lockins"] is not None for r in records)
    report = (out / "report.md").read_text()
    assert "### Which requirements fail" in report and "0 of 2 cells meet every requirement" in report
    assert "| m2.completed_pct | [90, 100] | 2 | 2 |" in report                      # failing in both cells
    assert "| stimulation | paratope | 1 | 0 |" in report                            # per axis value
    assert cli.main(["analyze", str(out), "--lockins-only"]) == 0
    pooled = json.loads((out / "lockins.json").read_text())["by_axis"]
    assert {(r["axis"], r["value"], r["world"]) for r in pooled} >= {
        ("stimulation", "paratope", "M1"), ("stimulation", "complement", "M2"), ("total", "null", "M1")}
    total_m1 = next(r for r in pooled if (r["axis"], r["world"]) == ("total", "M1"))["lockins"]
    cells_m1 = [g["lockins"] for g in json.loads((out / "lockins.json").read_text())["groups"] if g["world"] == "M1"]
    assert total_m1["runs"] == sum(g["runs"] for g in cells_m1) == 2          # one value: every cell pooled
    assert total_m1["count"] == sum(g["count"] for g in cells_m1)
    assert "## By axis value" in (out / "lockins.md").read_text()
