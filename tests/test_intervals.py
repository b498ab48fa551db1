"""Confidence intervals and Holm's correction (arbiter_core.results.intervals)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arbiter_core.results.intervals import bootstrap_mean_ci, holm, wilson_ci

# Newcombe (1998), Stat. Med. 17:857-872, Table I, method 3 (Wilson score, no continuity correction)
NEWCOMBE = [(81, 263, 0.2553, 0.3662), (15, 148, 0.0624, 0.1605), (0, 20, 0.0, 0.1611), (1, 29, 0.0061, 0.1718)]


@pytest.mark.parametrize("k,n,low,high", NEWCOMBE + [(0, 10, 0.0, 0.2775), (5, 10, 0.2366, 0.7634)])
def test_wilson_against_published_values(k, n, low, high):
    lo, hi = wilson_ci(k, n)
    assert lo == pytest.approx(low, abs=5e-5)
    assert hi == pytest.approx(high, abs=5e-5)


def test_wilson_edges_and_symmetry():
    assert wilson_ci(0, 0) is None
    assert wilson_ci(10, 10)[1] == 1.0 and wilson_ci(0, 10)[0] == 0.0
    lo, hi = wilson_ci(3, 10)
    lo2, hi2 = wilson_ci(7, 10)
    assert (lo, hi) == pytest.approx((1 - hi2, 1 - lo2))
    assert wilson_ci(5, 10, confidence=0.99)[0] < wilson_ci(5, 10)[0]
    with pytest.raises(ValueError):
        wilson_ci(11, 10)
    with pytest.raises(ValueError):
        wilson_ci(1, 10, confidence=1.0)


@given(n=st.integers(1, 500), data=st.data())
def test_wilson_holds_the_share(n, data):
    k = data.draw(st.integers(0, n))
    lo, hi = wilson_ci(k, n)
    assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_wilson_coverage_is_near_nominal():
    rng = np.random.default_rng(7)
    p, n = 0.3, 40
    ks = rng.binomial(n, p, size=4000)
    covered = np.mean([lo <= p <= hi for lo, hi in (wilson_ci(int(k), n) for k in ks)])
    assert 0.93 <= covered <= 0.97


def test_holm_hand_example():
    # sorted: 0.005*4 = 0.02, 0.01*3 = 0.03, 0.03*2 = 0.06, max(0.06, 0.04*1) = 0.06
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])


def test_holm_keeps_none_in_place_and_caps_at_one():
    out = holm([None, 0.2, None, 0.01])
    assert out[0] is None and out[2] is None
    assert out[1] == pytest.approx(0.2) and out[3] == pytest.approx(0.02)
    assert holm([0.6, 0.7]) == [1.0, 1.0]
    assert holm([]) == [] and holm([None]) == [None]
    assert holm([0.04]) == [0.04]


@given(st.lists(st.one_of(st.none(), st.floats(0.0, 1.0)), max_size=12))
def test_holm_is_monotone_and_no_smaller(ps):
    adj = holm(ps)
    assert [a is None for a in adj] == [p is None for p in ps]
    pairs = sorted((p, a) for p, a in zip(ps, adj) if p is not None)
    m = len(pairs)
    for p, a in pairs:
        assert p <= a <= 1.0 and a <= min(1.0, m * p) + 1e-12
    assert all(a1 <= a2 for (_, a1), (_, a2) in zip(pairs, pairs[1:]))


def test_bootstrap_small_cases():
    assert bootstrap_mean_ci([]) is None
    assert bootstrap_mean_ci([None, None]) is None
    assert bootstrap_mean_ci([4.5]) == (4.5, 4.5)
    assert bootstrap_mean_ci([2.0, 2.0, 2.0]) == (2.0, 2.0)
    # two values: the resampled means are 0, 1/2, 1 with chances 1/4, 1/2, 1/4
    assert bootstrap_mean_ci([0.0, 1.0], n_boot=4000) == (0.0, 1.0)
    assert bootstrap_mean_ci([0.0, None, 1.0], n_boot=4000) == (0.0, 1.0)


def test_bootstrap_reproducible_by_seed():
    x = np.random.default_rng(3).exponential(10.0, 25)
    a = bootstrap_mean_ci(x, seed=11)
    assert a == bootstrap_mean_ci(list(x), seed=11)
    assert a != bootstrap_mean_ci(x, seed=12)


def test_bootstrap_matches_the_normal_interval_for_a_large_sample():
    x = np.random.default_rng(5).normal(50.0, 10.0, 400)
    lo, hi = bootstrap_mean_ci(x, n_boot=4000, seed=1)
    half = 1.96 * x.std(ddof=0) / np.sqrt(x.size)
    assert lo == pytest.approx(x.mean() - half, abs=0.15 * half)
    assert hi == pytest.approx(x.mean() + half, abs=0.15 * half)
    lo99, hi99 = bootstrap_mean_ci(x, n_boot=4000, seed=1, confidence=0.99)
    assert lo99 < lo and hi < hi99


def test_bootstrap_coverage_is_near_nominal():
    rng = np.random.default_rng(2)
    hits = 0
    for i in range(300):
        lo, hi = bootstrap_mean_ci(rng.normal(0.0, 1.0, 30), n_boot=1000, seed=i)
        hits += lo <= 0.0 <= hi
    assert 0.89 <= hits / 300 <= 0.98


@settings(max_examples=60)
@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=30), st.integers(0, 2**32 - 1))
def test_bootstrap_holds_the_mean_within_the_range(values, seed):
    lo, hi = bootstrap_mean_ci(values, n_boot=200, seed=seed)
    mean = float(np.mean(values))
    eps = 1e-9 * max(1.0, max(abs(v) for v in values))  # float rounding of a mean of equal values
    assert min(values) - eps <= lo <= mean <= hi <= max(values) + eps


def test_bootstrap_rejects_bad_settings():
    with pytest.raises(ValueError):
        bootstrap_mean_ci([1.0, 2.0], confidence=0.0)
    with pytest.raises(ValueError):
        bootstrap_mean_ci([1.0, 2.0], n_boot=0)
