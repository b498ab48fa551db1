"""The calibration studies (examples/ref3-bk1.yaml, calibration.yaml, stall-mu.yaml,
rl-sensitivity.yaml, paper-robust.yaml, paper-calibrated.yaml): each full file plans
its whole grid, and a reduced version of the same file (``--set`` overrides:
one paratope, one run, 20 s episodes, a few cells) runs through the CLI and writes its
outputs. The full studies take minutes and never run here."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from arbiter_core.cli import app as cli
from arbiter_core.experiments import load_experiment
from arbiter_core.experiments.output import RUNS_FILE, read_runs
from arbiter_core.experiments.sweep import format_value

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
QUICK = ["--workers", "1", "--set", "time_limit=20", "--set", "report.plots=false"]


def run_reduced(tmp_path, name: str, *overrides: str) -> Path:
    out = tmp_path / name
    args = ["run", str(EXAMPLES / f"{name}.yaml"), "--out", str(out), *QUICK]
    for o in overrides:
        args += ["--set", o]
    assert cli.main(args) == 0
    return out


def rows_of(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def axis_values(sweep) -> dict[str, list]:
    return {a.name: list(a.values) for a in sweep.axes}


def test_ref3_bk1_plans_the_b_k1_map():
    sw = load_experiment(EXAMPLES / "ref3-bk1.yaml")
    assert axis_values(sw) == {"total": [None, 1], "step": [1.0, 0.1, 0.01],
                               "b": [10, 20, 40, 80, 160, 320, 640],
                               "k1": [0.5, 0.55, 0.575, 0.6, 0.65, 0.7, 0.8, 1.0]}
    cell = sw.cells[0]
    assert cell.systems["I_D"].params["k2"] == 0.05
    assert cell.stages[0].world == "M1" and cell.stages[0].runs == {"D1": 3, "D2": 3}
    assert cell.report["sweep_phi"] == "stage"


def test_ref3_bk1_reduced_runs(tmp_path, capsys):
    out = run_reduced(tmp_path, "ref3-bk1", "stages.0.runs={D1: 1, D2: 1}", "sweep.b.values=[10, 80]",
                      "sweep.k1.values=[0.65]", "sweep.step.values=[1.0, 0.01]", "sweep.total.values=[null]")
    rows = rows_of(out / "sweep.csv")
    assert [(r["step"], r["b"]) for r in rows] == [("1.0", "10"), ("1.0", "80"), ("0.01", "10"), ("0.01", "80")]
    assert all(r["idiotypic_difference_pct"] != "" and r["concentration_memory_pct"] != "" for r in rows)
    # each row's numbers are those of its own cell's runs in runs.jsonl
    records = read_runs(out / RUNS_FILE)
    for row in rows:
        mine = [r for r in records if r["stage"] == row["stage"] and r["system"] == row["system"]
                and format_value(r["cell"]["step"]) == row["step"] and format_value(r["cell"]["b"]) == row["b"]]
        assert int(row["n"]) == len(mine) == 2                # one run from D1, one from D2
        assert float(row["T"]) == pytest.approx(sum(r["T"] for r in mine) / len(mine))
        assert float(row["stalls"]) == pytest.approx(sum(r["stalls"] for r in mine) / len(mine))
        mu = 100 * sum(r["mu_rate"] for r in mine) / len(mine)
        assert float(row["idiotypic_difference_pct"]) == pytest.approx(mu)
    capsys.readouterr()


def test_stall_mu_plans_the_r7_r9_family():
    sw = load_experiment(EXAMPLES / "stall-mu.yaml")
    assert axis_values(sw) == {"free_mu": [0.13, 0.02], "stall_mu": [0, 0.1, 0.2, 0.33, 0.5, 0.75, 0.9, 1.0]}
    params = sw.cells[0].systems["S"].params
    assert params["condition"] == "stall" and params["stall_antigens"] == [5, 6]
    assert all(c["ranks"] == [2, 1, 1] for c in params["cases"].values())
    assert len(sw.cells[0].stages[0].runs) >= 10


def test_stall_mu_reduced_runs(tmp_path, capsys):
    out = run_reduced(tmp_path, "stall-mu", "paratopes.G.random.count=1", "stages.0.runs={G*: 1}",
                      "sweep.stall_mu.values=[0, 1.0]")
    rows = rows_of(out / "sweep.csv")
    assert [(r["free_mu"], r["stall_mu"]) for r in rows] == [("0.13", "0"), ("0.13", "1.0"), ("0.02", "0"),
                                                             ("0.02", "1.0")]
    assert "idiotypic_difference_pct" not in rows[0]   # no arbiter of the sweep declares it
    capsys.readouterr()


def test_rl_sensitivity_plans_every_rule_combination():
    sw = load_experiment(EXAMPLES / "rl-sensitivity.yaml")
    assert axis_values(sw) == {"object_rule": ["grew", "grew_not_reversing", "grew_by_margin", "cleared"],
                               "open_rule": ["distance", "distance_no_object", "distance_zav"],
                               "collision_fails": [True, False]}
    assert list(sw.cells[0].stages[0].systems) == ["I_D", "R4", "R8", "RL-only"]


def test_rl_sensitivity_reduced_ranks_i_d(tmp_path, capsys):
    out = run_reduced(tmp_path, "rl-sensitivity", "paratopes.G.random.count=1", "stages.0.runs={G*: 1}",
                      "sweep.object_rule.values=[grew, cleared]", "sweep.open_rule.values=[distance]",
                      "sweep.collision_fails.values=[true]")
    ranks = rows_of(out / "sweep_ranks.csv")
    assert [(r["object_rule"], r["reference"], r["systems"]) for r in ranks] == [("grew", "I_D", "4"),
                                                                                ("cleared", "I_D", "4")]
    assert all(1 <= int(r["rank"]) <= 4 for r in ranks)
    capsys.readouterr()


def test_calibration_targets_are_the_papers_i_d_numbers():
    sw = load_experiment(EXAMPLES / "calibration.yaml")
    assert sw.cells[0].report["targets"] == {
        "system": "I_D", "stage": "m1",
        "values": {"idiotypic_difference_pct": 21.0, "idiotypic_difference_stall_pct": 31.0, "T": 218.0,
                   "stalls": 21.0}, "scale": "relative", "require": {}}
    assert set(sw.cells[0].systems) == {"I_D"}          # no probabilistic system informs the calibration


def test_calibration_reduced_ranks_cells(tmp_path, capsys):
    out = run_reduced(tmp_path, "calibration", "paratopes.G.random.count=1", "stages.0.runs={G*: 1}",
                      "sweep.step.values=[1.0, 0.01]", "sweep.object_rule.values=[grew]",
                      "sweep.open_rule.values=[distance]", "sweep.collision_fails.values=[true]")
    ranked = rows_of(out / "sweep_targets.csv")
    assert [r["rank"] for r in ranked] == ["1", "2"]
    assert float(ranked[0]["distance"]) <= float(ranked[1]["distance"])
    capsys.readouterr()


@pytest.mark.parametrize("name", ["paper-robust", "paper-calibrated", "paper-calibrated-robust"])
def test_protocol_files_reduced_run_both_stages(tmp_path, capsys, name):
    full = load_experiment(EXAMPLES / f"{name}.yaml")
    generated = any(p.startswith("G") for p in full.stages[0].runs)
    overrides = (["paratopes.G.random.count=1", "stages.0.runs={G*: 1}", "stages.1.runs={G*: 1}"] if generated
                 else ["stages.0.runs={D1: 1}", "stages.1.runs={D1: 1}"])
    out = run_reduced(tmp_path, name, *overrides)
    summary = json.loads((out / "summary.json").read_text())
    m1 = [r["system"] for r in summary["table5"] if r["world"] == "M1"]
    m2 = [r["system"] for r in summary["table5"] if r["world"] == "M2"]
    assert m1 == ["I_D", "R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9"] and len(m2) == 2
    assert all(r["F_ci"] is not None or r["n"] < 2 for r in summary["table5"])
    assert {r["system"] for r in summary["table6"]} <= set(m1)
    capsys.readouterr()


def test_calibrated_files_differ_from_the_paper_only_in_the_calibrated_readings():
    """paper-calibrated(-robust).yaml: the paper's protocol under the first RL reading with step 0.1
    and the open rule distance_no_object (docs/assumptions.md, "Calibration"), nothing else changed."""
    for calibrated, base in (("paper-calibrated", "paper-first-rules"), ("paper-calibrated-robust", "paper-robust")):
        cal, ref = load_experiment(EXAMPLES / f"{calibrated}.yaml"), load_experiment(EXAMPLES / f"{base}.yaml")
        assert cal.systems["I_D"].params == {**ref.systems["I_D"].params, "step": 0.1}
        assert cal.components == {"pioneer-rl": {"object_rule": "grew", "open_rule": "distance_no_object",
                                                 "forward_distance": 0.25, "collision_fails": True}}
        assert {k: v for k, v in cal.systems.items() if k != "I_D"} == \
            {k: v for k, v in ref.systems.items() if k != "I_D"}
        assert [(s.world, s.runs, s.systems) for s in cal.stages] == [(s.world, s.runs, s.systems) for s in ref.stages]
