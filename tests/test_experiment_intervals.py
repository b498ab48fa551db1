"""Uncertainty in the tables: intervals in Table 5 (table5.csv, summary.json, report.md)
and Holm-corrected levels in Table 6."""
from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

import experiment_fakes as fakes
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.results.intervals import bootstrap_mean_ci, wilson_ci
from arbiter_core.views.report import build_report
from arbiter_core.results.intervals import ci_seed
from arbiter_core.results.stats import analyse

CI_KEYS = ("T_ci", "stalls_ci", "F_ci", "mu_pct_ci", "good_pct_ci", "bad_pct_ci", "completed_pct_ci")


def records(seed: int = 1) -> list[dict]:
    rng = np.random.default_rng(seed)
    rs = []
    for stage, world, systems in (("m1", "M1", {"I_D": 0, "R1": 40, "R2": 15, "R3": 80}), ("m2", "M2", {"I_D": 0, "R2": 30})):
        for sy, shift in systems.items():
            for i in range(8):
                T = float(min(300.0, rng.uniform(100, 250) + shift))
                rs.append({"run_id": f"{stage}/{sy}/{i}", "stage": stage, "world": world, "system": sy, "T": T,
                           "stalls": int(rng.integers(2, 30)), "completed": T < 300.0 and bool(rng.random() < 0.7),
                           "mu_rate": float(rng.uniform(0.1, 0.3)) if sy != "R3" or i else None})
    return rs


def test_table5_rows_carry_bootstrap_and_wilson_intervals():
    rs = records()
    out = analyse(rs, reference="I_D", seed=11)
    F = {run["run_id"]: run["F"] for st in out["stages"] for run in st["runs"]}
    good = {run["run_id"]: run["good"] for st in out["stages"] for run in st["runs"]}
    bad = {run["run_id"]: run["bad"] for st in out["stages"] for run in st["runs"]}
    for row in out["table5"]:
        mine = [r for r in rs if r["stage"] == row["stage"] and r["system"] == row["system"]]
        n = len(mine)
        expect_T = bootstrap_mean_ci([r["T"] for r in mine], seed=ci_seed(11, row["stage"], row["system"], "T"))
        assert row["T_ci"] == pytest.approx(list(expect_T))
        expect_F = bootstrap_mean_ci([F[r["run_id"]] for r in mine], seed=ci_seed(11, row["stage"], row["system"], "F"))
        assert row["F_ci"] == pytest.approx(list(expect_F))
        mu = bootstrap_mean_ci([r["mu_rate"] for r in mine], seed=ci_seed(11, row["stage"], row["system"], "mu_pct"))
        assert row["mu_pct_ci"] == pytest.approx([100 * mu[0], 100 * mu[1]])
        for key, k in (("completed_pct", sum(r["completed"] for r in mine)),
                       ("good_pct", sum(good[r["run_id"]] for r in mine)),
                       ("bad_pct", sum(bad[r["run_id"]] for r in mine))):
            lo, hi = wilson_ci(k, n)
            assert row[f"{key}_ci"] == pytest.approx([100 * lo, 100 * hi])
            assert row[key] == pytest.approx(100 * k / n)
        for key in CI_KEYS:
            lo, hi = row[key]
            assert lo <= row[key[:-3]] <= hi, key
    # the same rows with the intervals in summary["stages"]
    assert out["stages"][0]["systems"]["R1"]["T_ci"] == out["table5"][1]["T_ci"]


def test_intervals_are_reproducible_and_follow_the_seed_and_confidence():
    rs = records()
    a, b = analyse(rs, seed=3), analyse(rs, seed=3)
    assert a["table5"] == b["table5"]
    c = analyse(rs, seed=4)
    assert [r["T_ci"] for r in c["table5"]] != [r["T_ci"] for r in a["table5"]]
    assert [r["completed_pct_ci"] for r in c["table5"]] == [r["completed_pct_ci"] for r in a["table5"]]
    narrow = analyse(rs, seed=3, confidence=0.8)
    for w, n in zip(a["table5"], narrow["table5"]):
        for key in ("T_ci", "F_ci", "completed_pct_ci"):
            assert n[key][1] - n[key][0] <= w[key][1] - w[key][0] + 1e-12
    assert a["intervals"]["confidence"] == 0.95 and narrow["intervals"]["confidence"] == 0.8


def test_no_values_gives_no_interval():
    rs = [r for r in records() if r["stage"] == "m1"]
    for r in rs:
        if r["system"] == "R3":
            r["mu_rate"] = None
    row = next(r for r in analyse(rs)["table5"] if r["system"] == "R3")
    assert row["mu_pct"] is None and row["mu_pct_ci"] is None
    assert row["T_ci"] is not None


def holm_by_hand(ps):
    """Holm adjusted p-values, written out for at most 3 p-values."""
    order = sorted(range(len(ps)), key=lambda i: ps[i])
    m = len(ps)
    adjusted = [0.0] * m
    a1 = min(1.0, m * ps[order[0]])
    adjusted[order[0]] = a1
    if m > 1:
        a2 = max(a1, min(1.0, (m - 1) * ps[order[1]]))
        adjusted[order[1]] = a2
    if m > 2:
        adjusted[order[2]] = max(a2, min(1.0, ps[order[2]]))
    return adjusted


def test_table6_holm_levels_across_the_systems_of_a_stage():
    rs = records()
    out = analyse(rs, reference="I_D")
    m1 = [row for row in out["table6"] if row["stage"] == "m1"]
    assert [row["system"] for row in m1] == ["R1", "R2", "R3"]
    ref = [r["T"] for r in rs if r["stage"] == "m1" and r["system"] == "I_D"]
    ps = [sps.ttest_ind([r["T"] for r in rs if r["stage"] == "m1" and r["system"] == s], ref,
                        equal_var=False, alternative="greater").pvalue for s in ("R1", "R2", "R3")]
    for row, p, adj in zip(m1, ps, holm_by_hand(ps)):
        assert row["T"] == pytest.approx(100 * (1 - p))
        assert row["T_holm"] == pytest.approx(100 * (1 - adj))
        for key in ("T", "stalls", "F"):
            assert row[f"{key}_holm"] <= row[key] + 1e-9
    # one comparison in stage m2: Holm changes nothing
    (m2,) = [row for row in out["table6"] if row["stage"] == "m2"]
    for key in ("T", "stalls", "F"):
        assert m2[f"{key}_holm"] == pytest.approx(m2[key])


def test_an_undefined_test_is_left_out_of_the_family():
    rs = [r for r in records() if r["stage"] == "m1" and (r["system"] != "R3" or r["run_id"].endswith("/0"))]
    rows = analyse(rs, reference="I_D")["table6"]
    r3 = next(row for row in rows if row["system"] == "R3")
    assert r3["T"] is None and r3["T_holm"] is None  # one run: no test
    ps = [1 - row["T"] / 100 for row in rows if row["system"] != "R3"]
    for row, adj in zip([row for row in rows if row["system"] != "R3"], holm_by_hand(ps)):
        assert row["T_holm"] == pytest.approx(100 * (1 - adj))


# -- on a real (small) experiment, with generated paratopes --------------------------------------

CONFIG = fakes.CONFIG.replace("systems:\n", "paratopes:\n  G: {random: {count: 3, seed: 9}}\nsystems:\n", 1) \
    .replace("runs: {D1: 2, D2: 2}", "runs: {G*: 2}").replace("runs: {D1: 2, D3: 2}", "runs: {G0: 2, D3: 1}")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("iv")
    (tmp / "exp.yaml").write_text(CONFIG, encoding="utf-8")
    out = tmp / "out"
    summary = run_experiment(load_experiment(tmp / "exp.yaml"), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    return out, summary


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_table5_csv_and_summary_json_carry_the_intervals(run_dir):
    out, summary = run_dir
    runs = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert {r["paratope"] for r in runs if r["stage"] == "s1"} == {"G0", "G1", "G2"}
    saved = json.loads((out / "summary.json").read_text())
    rows = read_csv(out / "table5.csv")
    header = list(rows[0])
    for key in ("T", "stalls", "F", "mu_pct", "good_pct", "bad_pct", "completed_pct"):
        i = header.index(key)
        assert header[i + 1: i + 3] == [f"{key}_low", f"{key}_high"]
    assert len(rows) == len(saved["table5"]) == 5
    for row, js in zip(rows, saved["table5"]):
        assert (row["stage"], row["system"]) == (js["stage"], js["system"])
        for key in ("T", "stalls", "F", "mu_pct", "good_pct", "bad_pct", "completed_pct"):
            lo, hi = js[f"{key}_ci"]
            assert float(row[f"{key}_low"]) == pytest.approx(lo) and float(row[f"{key}_high"]) == pytest.approx(hi)
            assert lo <= js[key] <= hi
        n = js["n"]
        k = round(js["completed_pct"] * n / 100)
        assert js["completed_pct_ci"] == pytest.approx([100 * v for v in wilson_ci(k, n)])
    assert saved["intervals"]["confidence"] == 0.95
    # rebuilt from the directory alone: the same intervals (the bootstrap is seeded)
    assert build_report(out, plots=False)["table5"] == summary["table5"]


def test_table6_csv_and_report_md(run_dir):
    out, summary = run_dir
    rows = read_csv(out / "table6.csv")
    assert {"T_holm", "stalls_holm", "F_holm"} <= set(rows[0])
    assert [r["system"] for r in rows if r["stage"] == "s1"] == ["FR1", "FR2"]
    md = (out / "report.md").read_text()
    first = summary["table5"][0]
    cell = f"{first['F']:.0f} [{first['F_ci'][0]:.0f}, {first['F_ci'][1]:.0f}]"
    assert cell in md
    assert re.search(r"\| T \(Holm\) \| σ \(Holm\) \| F \(Holm\) \|", md)
    assert "a 95 % interval: percentile bootstrap of the mean (2000 resamples, seeded)" in md and "Holm" in md


def test_report_confidence_and_bootstrap_are_configurable(tmp_path):
    text = CONFIG.replace("report: {plots: false}", "report: {plots: false, confidence: 0.9, bootstrap: 500}")
    (tmp_path / "exp.yaml").write_text(text, encoding="utf-8")
    exp = load_experiment(tmp_path / "exp.yaml")
    assert exp.report["confidence"] == 0.9 and exp.report["bootstrap"] == 500
    base = CONFIG
    (tmp_path / "b.yaml").write_text(base, encoding="utf-8")
    assert load_experiment(tmp_path / "b.yaml").fingerprint == exp.fingerprint  # a report option only
    for bad, expected in (("confidence: 1.0", r"report\.confidence: expected a number in \(0, 1\), got 1"),
                          ("confidence: 0", r"report\.confidence: expected a number > 0, got 0"),
                          ("bootstrap: 0", r"report\.bootstrap: expected an integer >= 1, got 0")):
        (tmp_path / "c.yaml").write_text(CONFIG.replace("report: {plots: false}", f"report: {{plots: false, {bad}}}"),
                                         encoding="utf-8")
        with pytest.raises(ArbiterInputError, match=expected):
            load_experiment(tmp_path / "c.yaml")
