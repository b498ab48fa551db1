"""Metrics of Section 4: phi (Eq. 17), F (Eq. 16), good and bad runs, Tables 5 and 6."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.results.stats import analyse, bad_mask, fitness, phi_of, significance, stage_metrics


def rec(i, system, T, stalls, stage="m1", world="M1", mu=0.2, completed=True):
    return {"run_id": f"{stage}/{system}/{i}", "stage": stage, "world": world, "system": system,
            "T": T, "stalls": stalls, "completed": completed, "mu_rate": mu,
            "mu_rate_stall": 0.3, "mu_rate_free": 0.1, "idiotypic_difference_stall": None,
            "idiotypic_difference_free": None, "antibody_usage": [1, 2, 3]}


def test_phi_and_F_by_hand():
    T, s = np.array([100.0, 200.0, 300.0]), np.array([10.0, 20.0, 30.0])
    assert phi_of(T, s) == pytest.approx(10.0)
    assert fitness(T, s, 10.0) == pytest.approx([100.0, 200.0, 300.0])
    # F weighs time and stalls equally on average: mean(T) == mean(phi * sigma)
    rng = np.random.default_rng(0)
    T, s = rng.uniform(100, 400, 50), rng.integers(0, 60, 50).astype(float)
    phi = phi_of(T, s)
    assert np.mean(phi * s) == pytest.approx(np.mean(T))


def test_no_stalls_gives_phi_zero_and_F_half_T():
    T, s = np.array([100.0, 300.0]), np.zeros(2)
    assert phi_of(T, s) == 0.0
    assert fitness(T, s, 0.0) == pytest.approx([50.0, 150.0])


@pytest.mark.parametrize("n,expected", [(24, 3), (120, 12), (12, 2), (10, 1), (5, 1), (1, 1)])
def test_bad_is_the_worst_ceil_tenth(n, expected):
    F = np.arange(n, dtype=float)
    mask = bad_mask(F)
    assert mask.sum() == expected
    assert set(np.flatnonzero(mask)) == set(range(n - expected, n))


def test_bad_includes_ties_at_the_threshold():
    F = np.array([1.0, 2.0, 3.0, 5.0, 5.0, 5.0, 4.0, 0.0, 1.0, 2.0])  # n=10 -> 1 worst, tied 3 ways
    assert bad_mask(F).sum() == 3


def test_stage_metrics():
    rs = [rec(0, "A", 100, 10), rec(1, "A", 200, 20), rec(2, "B", 300, 30), rec(3, "B", 400, 40, completed=False)]
    m = stage_metrics(rs)
    assert m["phi"] == pytest.approx(250 / 25)
    F = [100, 200, 300, 400]
    assert [r["F"] for r in m["runs"]] == pytest.approx(F)
    assert m["mean_F"] == pytest.approx(250)
    assert [r["good"] for r in m["runs"]] == [True, True, False, False]
    assert [r["bad"] for r in m["runs"]] == [False, False, False, True]
    a, b = m["systems"]["A"], m["systems"]["B"]
    assert (a["T"], a["stalls"], a["F"], a["good_pct"], a["bad_pct"]) == pytest.approx((150, 15, 150, 100, 0))
    assert (b["F"], b["good_pct"], b["bad_pct"], b["completed_pct"]) == pytest.approx((350, 0, 50, 50))
    assert a["mu_pct"] == pytest.approx(20) and a["mu_stall_pct"] == pytest.approx(30)
    assert a.get("idiotypic_difference_stall_pct") is None   # no arbiter declares it here
    assert a["antibody_usage"] == [2, 4, 6]


def test_stage_metrics_without_intervals_has_the_same_means_and_draws_no_bootstrap(monkeypatch):
    rs = [rec(0, "A", 100, 10), rec(1, "A", 200, 20), rec(2, "B", 300, 30), rec(3, "B", 400, 40, completed=False)]
    full = stage_metrics(rs)
    import arbiter_core.results.stats as stats_module

    def no_bootstrap(*args, **kwargs):
        raise AssertionError("a bootstrap was drawn")
    monkeypatch.setattr(stats_module, "mean_interval", no_bootstrap)
    monkeypatch.setattr(stats_module, "wilson_ci", no_bootstrap)
    lean = stage_metrics(rs, intervals=False)
    for label in ("A", "B"):
        assert not any(k.endswith("_ci") for k in lean["systems"][label])
        assert lean["systems"][label] == {k: v for k, v in full["systems"][label].items() if not k.endswith("_ci")}
    assert {k: v for k, v in lean.items() if k != "systems"} == {k: v for k, v in full.items() if k != "systems"}


def test_choosing_the_best_system_and_a_sweeps_rows_draw_no_bootstrap(tmp_path, monkeypatch):
    """experiment.resolve_stage (every planning pass) and sweep_rows need the means only."""
    import experiment_fakes as fakes
    import arbiter_core.results.stats as stats_module
    from arbiter_core.experiments import parse_experiment
    from arbiter_core.experiments import resolve_stage, run_experiment
    from arbiter_core.results.reader import load_output
    from arbiter_core.views.sweep_report import sweep_rows
    text = fakes.CONFIG + "sweep:\n  b: {path: systems.I_D.params.b, values: [10, 80]}\n"
    sw = parse_experiment(text, overrides=["stages.0.runs={D1: 1}", "stages.1.runs={D1: 1}"])
    out = tmp_path / "out"
    run_experiment(sw, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    meta, recs = load_output(out)

    def no_bootstrap(*args, **kwargs):
        raise AssertionError("a bootstrap was drawn")
    monkeypatch.setattr(stats_module, "mean_interval", no_bootstrap)
    rows, _ = sweep_rows(meta, recs)
    chosen = [resolve_stage(c, c.stages[1], recs) for c in sw.cells]  # I_D and the best of s1
    assert all(labels[0] == "I_D" and len(labels) <= 2 for labels in chosen)
    assert [r["system"] for r in rows if r["stage"] == "s2"] == [label for labels in chosen for label in labels]


def welch_one_tailed(x, y):
    """An independent Welch test: t, Welch-Satterthwaite df, upper tail."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    vx, vy = x.var(ddof=1) / x.size, y.var(ddof=1) / y.size
    t = (x.mean() - y.mean()) / math.sqrt(vx + vy)
    df = (vx + vy) ** 2 / (vx ** 2 / (x.size - 1) + vy ** 2 / (y.size - 1))
    return sps.t.sf(t, df)


def test_significance_is_one_tailed_welch():
    rng = np.random.default_rng(3)
    ref = rng.normal(200, 30, 12)
    worse = rng.normal(260, 80, 12)
    level = significance(worse, ref)
    assert level == pytest.approx(100 * (1 - welch_one_tailed(worse, ref)), rel=1e-9)
    assert level > 95
    # the other direction: a better system gets a low level
    assert significance(ref, worse) == pytest.approx(100 - level, rel=1e-9)


def test_significance_degenerate_cases():
    assert significance([1.0], [2.0, 3.0]) is None
    assert significance([5.0, 5.0], [5.0, 5.0]) is None
    assert significance([6.0, 6.0], [5.0, 5.0]) == 100.0
    assert significance([4.0, 4.0], [5.0, 5.0]) == 0.0


def test_analyse_tables():
    rng = np.random.default_rng(1)
    rs = []
    for stage, world, systems in (("m1", "M1", ["I_D", "R1", "R2"]), ("m2", "M2", ["I_D", "R2"])):
        for sy in systems:
            for i in range(6):
                rs.append(rec(i, sy, float(rng.uniform(100, 300)), int(rng.integers(5, 40)), stage, world))
    out = analyse(rs, reference="I_D")
    assert [(r["stage"], r["system"]) for r in out["table5"]] == [
        ("m1", "I_D"), ("m1", "R1"), ("m1", "R2"), ("m2", "I_D"), ("m2", "R2")]
    assert [(r["stage"], r["system"]) for r in out["table6"]] == [("m1", "R1"), ("m1", "R2"), ("m2", "R2")]
    assert "Welch" in out["ttest"]
    # phi is per stage (world), so F of a stage-2 run uses stage 2's phi only
    m2 = [r for r in rs if r["stage"] == "m2"]
    phi2 = np.mean([r["T"] for r in m2]) / np.mean([r["stalls"] for r in m2])
    assert out["stages"][1]["phi"] == pytest.approx(phi2)
    row = out["table6"][2]
    F = {r["run_id"]: r["F"] for r in out["stages"][1]["runs"]}
    x = [F[r["run_id"]] for r in m2 if r["system"] == "R2"]
    y = [F[r["run_id"]] for r in m2 if r["system"] == "I_D"]
    assert row["F"] == pytest.approx(100 * (1 - welch_one_tailed(x, y)))
