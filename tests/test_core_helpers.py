"""The small shared helpers: standardize (the memory arbiter's z-scores), check_choice / check_flag (validation),
fmt_interval (report), stall_starts and normalized_concentrations (scene)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from arbiter_core.errors import ArbiterInputError
from arbiter_core.results.tables import fmt_ci, fmt_interval
from arbiter_core.views.scene import normalized_concentrations, stall_starts
from arbiter_memory.arbiter import standardize
from arbiter_core.validation import check_choice, check_flag

finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(arrays(np.float64, st.integers(2, 30), elements=finite))
def test_standardize_has_mean_0_and_sd_1_or_is_zero(x):
    z = standardize(x)
    if np.ptp(x) == 0 or x.std() <= 1e-12:
        assert np.all(z == 0.0)
    elif x.std() > 1e-6 * max(1.0, float(np.abs(x).max())):   # well above rounding
        assert z.mean() == pytest.approx(0.0, abs=1e-6) and z.std() == pytest.approx(1.0, rel=1e-6)
        assert np.all(np.diff(z[np.argsort(x, kind="stable")]) >= -1e-12)   # order kept


def test_standardize_known_answer():
    np.testing.assert_allclose(standardize(np.array([1.0, 2.0, 3.0])), [-1.224744871, 0.0, 1.224744871])


def test_check_choice_and_check_flag():
    assert check_choice("rule", "b", ("a", "b")) == "b"
    for bad in ("c", 1, None, ["a"]):
        with pytest.raises(ArbiterInputError, match=r"^rule: expected one of a, b, got "):
            check_choice("rule", bad, ("a", "b"))
    assert check_flag("memory", True) is True and check_flag("memory", np.bool_(False)) is False
    for bad in (0, 1, "true", None):
        with pytest.raises(ArbiterInputError, match=r"^memory: expected true or false, got "):
            check_flag("memory", bad)


def test_fmt_interval_and_the_markdown_cell():
    assert fmt_interval([1.25, 3.5], 1) == "[1.2, 3.5]" and fmt_interval((0, 1), 0) == "[0, 1]"
    assert fmt_interval(None, 1) is None and fmt_interval([1.0], 1) is None
    assert fmt_ci(2.0, [1.0, 3.0], 1) == "2.0 [1.0, 3.0]"
    assert fmt_ci(2.0, None, 1) == "2.0" and fmt_ci(None, [1.0, 3.0], 1) == "n/a"


@given(st.lists(st.booleans(), max_size=40))
def test_stall_starts_are_the_first_iteration_of_each_stall(stalled):
    starts = stall_starts(np.array(stalled, dtype=bool))
    want = [s and (i == 0 or not stalled[i - 1]) for i, s in enumerate(stalled)]
    assert starts.tolist() == want
    runs = sum(1 for i, s in enumerate(stalled) if s and (i == 0 or not stalled[i - 1]))
    assert int(starts.sum()) == runs


@given(arrays(np.float64, st.tuples(st.integers(1, 10), st.integers(1, 8)), elements=st.floats(0, 1e3)))
def test_normalized_concentrations_sum_to_one_per_row(C):
    Cn = normalized_concentrations(C)
    sums = C.sum(axis=1)
    for row, total, orig in zip(Cn, sums, C):
        if total >= 1e-12:
            assert row.sum() == pytest.approx(1.0) and np.allclose(row * total, orig, rtol=1e-9, atol=1e-12)
        else:                                   # an all-zero (or vanishing) row is not blown up
            np.testing.assert_allclose(row, orig / 1e-12)
