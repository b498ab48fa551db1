"""The numbers of a replications run (results.replications) on hand-made records: rank
distribution, Tables 5 and 6 pooled over the replications, the claims and their power."""
from __future__ import annotations

import numpy as np
import pytest

from arbiter_core.results import replications as R
from arbiter_core.results.stats import analyse, welch_p

STAGES = [("m1", "M1"), ("m2", "M2")]
ORDER = ["I_D", "R1", "R8", "HAND"]


def rec(k, stage, system, i, T, stalls=10):
    return {"run_id": f"{k}/{stage}/{system}/{i:02d}", "replication": k, "stage": stage,
            "world": dict(STAGES)[stage], "system": system, "T": float(T), "stalls": stalls, "completed": T < 1500,
            "mu_rate": 0.2, "stall_iterations": 10, "free_iterations": 90, "mu_rate_stall": 0.3,
            "mu_rate_free": 0.2, "lockins": int(system == "I_D" and i == 0), "lockin_iterations": 0}


def records(K=4, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(K):
        for system, T in (("I_D", 200), ("R1", 400), ("R8", 250 if k % 2 else 150), ("HAND", 100)):
            out += [rec(k, "m1", system, i, rng.normal(T, 20), 10 + i % 3) for i in range(12)]
        comparator = "R8" if k % 2 == 0 else "R1"                 # the M2 comparator changes
        out += [rec(k, "m2", s, i, rng.normal(T, 30)) for s, T in (("I_D", 300), (comparator, 500))
                for i in range(12)]
    return out


def tables_of(recs):
    reps = R.by_replication(recs)
    tables = R.replication_tables(reps, {k: 10 + k for k in reps}, stages=STAGES, reference="I_D", order=ORDER,
                                  baselines=["HAND"])
    return reps, tables, R.run_rows(tables, reps)


def test_each_replication_is_the_protocol_on_its_own():
    recs = records()
    reps, tables, rows = tables_of(recs)
    assert sorted(reps) == [0, 1, 2, 3]
    for k, rs in reps.items():
        own = analyse(rs, stages=STAGES, reference="I_D", order=ORDER, seed=10 + k, baselines=["HAND"])
        assert tables[k]["table5"] == own["table5"] and tables[k]["table6"] == own["table6"]
    F = {(r["run_id"]): r["F"] for r in rows}
    phi0 = next(s for s in tables[0]["stages"] if s["stage"] == "m1")["phi"]
    r0 = next(r for r in recs if r["replication"] == 0 and r["stage"] == "m1")
    assert F[r0["run_id"]] == pytest.approx((r0["T"] + phi0 * r0["stalls"]) / 2)   # its own replication's phi


def test_rank_distribution_counts_the_best_learner_per_replication():
    _, tables, _ = tables_of(records())
    dist = {d["system"]: d for d in R.rank_distribution(tables, "m1", baselines=["HAND"])}
    assert set(dist) == {"I_D", "R1", "R8"}                       # the baseline is no learner
    assert dist["R8"]["ranks"] == [1, 2, 1, 2] and dist["R8"]["best"] == 2 and dist["R8"]["best_pct"] == 50
    assert dist["I_D"]["ranks"] == [2, 1, 2, 1] and dist["I_D"]["median_rank"] == 1.5
    assert dist["R1"]["histogram"] == {"3": 4}


def test_pooled_tables_are_over_every_replications_runs():
    recs = records()
    _, tables, rows = tables_of(recs)
    t5 = R.pooled_table5(rows, STAGES, ORDER, seed=1, baselines=["HAND"])
    idm1 = next(r for r in t5 if r["stage"] == "m1" and r["system"] == "I_D")
    mine = [r for r in rows if r["stage"] == "m1" and r["system"] == "I_D"]
    assert idm1["n"] == 48 and idm1["replications"] == 4 and idm1["lockins"] == 4
    assert idm1["T"] == pytest.approx(np.mean([r["T"] for r in mine]))
    assert idm1["F"] == pytest.approx(np.mean([r["F"] for r in mine]))
    assert idm1["F_ci"][0] < idm1["F"] < idm1["F_ci"][1] and idm1["stall_ratio"] == pytest.approx(1.5)
    r8m2 = next(r for r in t5 if r["stage"] == "m2" and r["system"] == "R8")
    assert r8m2["n"] == 24 and r8m2["replications"] == 2         # only where R8 was the comparator
    t6 = R.pooled_table6(rows, STAGES, "I_D", ORDER, baselines=["HAND"])
    row = next(r for r in t6 if r["stage"] == "m1" and r["system"] == "R1")
    ref = [r["F"] for r in mine]
    assert row["F"] == pytest.approx(100 * (1 - welch_p([r["F"] for r in rows if r["stage"] == "m1"
                                                         and r["system"] == "R1"], ref)))
    assert "F_holm" in row and "F_holm" not in next(r for r in t6 if r["system"] == "HAND")


def test_claims_and_their_power():
    _, tables, rows = tables_of(records())
    cl = R.claims(tables, rows, "I_D", STAGES, baselines=["HAND"])
    by = {(c["stage"], c["system"], c["metric"], c["kind"]): c for c in cl}
    assert by[("m1", "I_D", "F", "best")]["held"] == [False, True, False, True]
    assert by[("m2", "I_D", "F", "best")]["held"] == [True] * 4
    assert ("m2", R.BEST_OF_EARLIER, "F", "worse") in by            # R8 or R1: pooled as one competitor
    assert len(by[("m2", R.BEST_OF_EARLIER, "T", "worse")]["data"]["other"]) == 48
    pw = {(p["stage"], p["system"], p["metric"], p["kind"]): p for p in R.power(cl, seed=3, resamples=400)}
    r1 = pw[("m1", "R1", "T", "worse")]                              # 400 against 200 s: always
    assert r1["held"] == 4 and r1["held_pct"] == 100 and r1["runs_needed"] == 6
    assert r1["resampled_pct"]["12"] == 100
    best = pw[("m1", "I_D", "F", "best")]                            # R8 is better half the time
    assert best["held_pct"] == 50 and best["held_pct_ci"][0] < 50 < best["held_pct_ci"][1]
    assert best["runs_needed"] is None                                # a mixture: never 80 %
    never = pw[("m2", R.BEST_OF_EARLIER, "stalls", "worse")]         # equal stalls: never significant
    assert never["runs_needed"] is None and never["resampled_pct"]["384"] < 20
    again = {(p["stage"], p["system"], p["metric"], p["kind"]): p for p in R.power(cl, seed=3, resamples=400)}
    assert again == pw                                               # seeded
