"""The stall effect mu_stall / mu_free, pooled over iterations and per run, with intervals,
and Table 5's extra columns (the two rates, both ratios, the lock-ins)."""
from __future__ import annotations

import csv
import io

import numpy as np
import pytest

from arbiter_core.results.stall_effect import pooled_stall_ratio, run_stall_ratio, stall_effect
from arbiter_core.results.stats import analyse
from arbiter_core.results.tables import (TABLE5_EXTRA_COLUMNS, csv_text, interval_columns, table5_csv_keys,
                                         table5_markdown)


def rec(i, system="I_D", *, stall=(10, 3), free=(90, 9), lockins=0, T=100.0, stalls=5):
    """A record with ``stall`` = (stall iterations, of which differing) and ``free`` likewise."""
    (ns, ds), (nf, df) = stall, free
    return {"run_id": f"m1/M1/{system}/D1/{i}", "stage": "m1", "world": "M1", "system": system, "T": T,
            "stalls": stalls, "completed": True, "mu_rate": (ds + df) / (ns + nf),
            "stall_iterations": ns, "free_iterations": nf,
            "mu_rate_stall": ds / ns if ns else None, "mu_rate_free": df / nf if nf else None,
            "lockins": lockins, "lockin_iterations": 25 * lockins}


def test_pooled_and_per_run_by_hand():
    rs = [rec(0, stall=(10, 3), free=(90, 9)), rec(1, stall=(30, 3), free=(70, 14))]
    # pooled: (6 / 40) / (23 / 160); per run: (0.3 / 0.1 + 0.1 / 0.2) / 2
    assert pooled_stall_ratio(rs) == pytest.approx((6 / 40) / (23 / 160))
    assert [run_stall_ratio(r) for r in rs] == pytest.approx([3.0, 0.5])
    got = stall_effect(rs, seed=5)
    assert got["stall_ratio"] == pytest.approx((6 / 40) / (23 / 160))
    assert got["stall_ratio_run"] == pytest.approx(1.75) and got["stall_ratio_runs"] == 2
    for key in ("stall_ratio", "stall_ratio_run"):
        low, high = got[f"{key}_ci"]
        assert low <= got[key] <= high
    assert got == stall_effect(rs, seed=5)                         # seeded
    assert "stall_ratio_ci" not in stall_effect(rs, intervals=False)


def test_undefined_cases_are_none_and_skipped_per_run():
    no_stall = rec(0, stall=(0, 0))
    no_free_difference = rec(1, free=(90, 0))
    assert run_stall_ratio(no_stall) is None and run_stall_ratio(no_free_difference) is None
    assert pooled_stall_ratio([no_free_difference]) is None
    assert pooled_stall_ratio([no_stall, no_free_difference]) == pytest.approx((3 / 10) / (9 / 180))  # pooled: defined
    got = stall_effect([no_stall, rec(2)])
    assert got["stall_ratio_runs"] == 1 and got["stall_ratio_run"] == pytest.approx(3.0)
    assert stall_effect([{"run_id": "x"}]) == {"stall_ratio": None, "stall_ratio_run": None, "stall_ratio_runs": 0,
                                               "stall_ratio_ci": None, "stall_ratio_run_ci": None}


def test_the_pooled_interval_resamples_runs():
    rng = np.random.default_rng(1)
    rs = [rec(i, stall=(int(n), int(rng.integers(0, n + 1))), free=(200, int(rng.integers(10, 60))))
          for i, n in enumerate(rng.integers(1, 20, size=30))]
    got = stall_effect(rs, n_boot=4000, seed=3)
    low, high = got["stall_ratio_ci"]
    assert low < got["stall_ratio"] < high
    boots = []
    for _ in range(300):                                          # a plain resampling, as a reference
        pick = [rs[i] for i in rng.integers(0, len(rs), len(rs))]
        boots.append(pooled_stall_ratio(pick))
    ref = np.quantile([b for b in boots if b is not None], [0.025, 0.975])
    assert low == pytest.approx(ref[0], rel=0.15) and high == pytest.approx(ref[1], rel=0.15)


def test_table5_carries_the_stall_effect_and_the_lockins():
    rs = [rec(i, stall=(10, 4), free=(90, 9), lockins=i % 2) for i in range(4)]
    rs += [rec(i, "R8", stall=(10, 1), free=(90, 18), T=150.0) for i in range(4)]
    t5 = analyse(rs, reference="I_D")["table5"]
    row = next(r for r in t5 if r["system"] == "I_D")
    assert row["stall_ratio"] == pytest.approx(4.0) and row["stall_ratio_run"] == pytest.approx(4.0)
    assert row["mu_stall_pct"] == pytest.approx(40) and row["mu_free_pct"] == pytest.approx(10)
    assert row["lockins"] == 2
    md = table5_markdown(t5)
    head = md.splitlines()[0]
    for _, title in TABLE5_EXTRA_COLUMNS:
        assert f"| {title} |" in head + " |"
    assert "| 40 | 10 | 4.00 [4.00, 4.00] | 4.00 [4.00, 4.00] | 2 |" in md
    table = list(csv.DictReader(io.StringIO(csv_text(interval_columns(t5), table5_csv_keys()))))
    assert float(table[0]["stall_ratio"]) == pytest.approx(4.0) and table[0]["stall_ratio_low"] == "4.0"
    assert table[0]["lockins"] == "2"
    without = [{k: v for k, v in r.items() if k not in ("lockins", "lockin_iterations")} for r in rs]
    assert next(r for r in analyse(without)["table5"] if r["system"] == "I_D")["lockins"] is None
