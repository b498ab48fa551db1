"""Lock-ins (arbiter_core.lockins): the definition on hand-built arrays and against a
brute-force reading of it, and on a real pinned trace (I_D in M2 under examples/paper.yaml,
seed 2010, run D1/5), where a run record counts them."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arbiter_core.experiments.experiment import lockin_fields
from arbiter_core.lockins import MIN_LENGTH, Stretch, lockin_counts, lockin_stretches

FIXTURE = Path(__file__).parent / "fixtures" / "traces" / "I_D-M2-lockin.npz"


def pinned() -> dict[str, np.ndarray]:
    with np.load(FIXTURE) as z:
        return {k: z[k] for k in z.files}


def arrays(chosen, tau, others=1.0, n=4):
    """S1 where the chosen antibody matches 0.5 and every other antibody ``others``."""
    chosen = np.asarray(chosen)
    S1 = np.full((len(chosen), n), others, dtype=np.float32)
    S1[np.arange(len(chosen)), chosen] = 0.5
    return chosen, np.asarray(tau, np.float32), S1


def test_a_stretch_of_failures_of_one_antibody_is_a_lockin_from_min_length():
    for k in (MIN_LENGTH - 1, MIN_LENGTH, 50):
        c, t, S = arrays([2] * k, [-0.1] * k)
        assert lockin_stretches(c, t, S) == ([Stretch(0, k, 2)] if k >= MIN_LENGTH else [])


def test_a_success_another_antibody_or_no_alternative_ends_a_stretch():
    c, t, S = arrays([1] * 60, [-0.2] * 60)
    t[25] = 0.0                                              # tau = 0 is not a failure
    assert lockin_stretches(c, t, S) == [Stretch(0, 25, 1), Stretch(26, 34, 1)]
    c2 = c.copy()
    c2[30] = 3
    assert lockin_stretches(c2, np.full(60, -0.1, np.float32), S) == [Stretch(0, 30, 1), Stretch(31, 29, 1)]
    S[40] = 0.0                                              # nothing else matches at iteration 40
    S[40, 1] = 0.5
    assert lockin_stretches(c, np.full(60, -0.1, np.float32), S, min_length=5) == [
        Stretch(0, 40, 1), Stretch(41, 19, 1)]
    assert lockin_counts(c, np.full(60, -0.1, np.float32), S, min_length=5) == (2, 59)


def test_the_locked_antibodys_own_match_does_not_count_as_an_alternative():
    c, t, S = arrays([0] * 30, [-0.1] * 30, others=0.0)
    assert lockin_stretches(c, t, S) == []


def brute_force(chosen, tau, S1, k):
    """Every maximal stretch of the definition, found iteration by iteration."""
    ok = [tau[i] < 0 and any(S1[i, j] > 0 for j in range(S1.shape[1]) if j != chosen[i]) for i in range(len(chosen))]
    out, i = [], 0
    while i < len(chosen):
        if not ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(chosen) and ok[j + 1] and chosen[j + 1] == chosen[i]:
            j += 1
        if j - i + 1 >= k:
            out.append(Stretch(i, j - i + 1, int(chosen[i])))
        i = j + 1
    return out


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), st.sampled_from([-0.2, -0.1, 0.0, 0.1]),
                          st.sampled_from([0.0, 0.3])), max_size=80), st.integers(1, 6))
def test_the_stretches_are_the_definitions(rows, k):
    chosen = np.array([r[0] for r in rows], dtype=np.int8)
    tau = np.array([r[1] for r in rows], dtype=np.float32)
    S1 = np.full((len(rows), 3), 0.0, dtype=np.float32).reshape(len(rows), 3)
    for i, r in enumerate(rows):
        S1[i, (r[0] + 1) % 3] = r[2]                         # the one alternative matches, or not
        S1[i, r[0]] = 0.4
    assert lockin_stretches(chosen, tau, S1, k) == brute_force(chosen, tau, S1, k)


def test_min_length_must_be_positive():
    with pytest.raises(ValueError, match="min_length"):
        lockin_stretches(np.zeros(3, int), np.zeros(3), np.zeros((3, 2)), 0)


def test_the_pinned_run_locks_into_fast_left_15_while_stalled():
    tr = pinned()
    found = lockin_stretches(tr["chosen"], tr["tau"], tr["S1"])
    assert [(s.antibody, s.length) for s in found] == [(4, 1738)]
    s = found[0]
    span = slice(s.start, s.start + s.length)
    assert np.bincount(tr["dominant"][span]).argmax() == 5                 # antigen 5, stalled
    assert np.all(tr["tau"][span] < 0) and np.mean(tr["collided"][span]) > 0.9
    assert s.start + s.length == 3000                                      # it lasts to the time limit


def test_a_run_record_counts_its_lockins_from_the_trace():
    tr = pinned()
    record = json.loads((FIXTURE.with_suffix(".json")).read_text())
    assert record["iterations"] == len(tr["chosen"]) and not record["completed"]
    assert lockin_fields(tr) == {"lockins": 1, "lockin_iterations": 1738}
    assert lockin_fields(None) == {"lockins": None, "lockin_iterations": None}
    assert lockin_fields({k: v for k, v in tr.items() if k != "S1"})["lockins"] is None
