"""Lock-ins: stretches in which an arbiter keeps choosing one failing antibody.

A lock-in is a stretch of at least ``min_length`` (:data:`MIN_LENGTH`, 20) consecutive
iterations in which one antibody is chosen, every iteration scores tau < 0 (Eq. 14's
score: the action failed), and in every iteration at least one other antibody has a
nonzero match S1 (Eq. 6), so that an alternative existed. Stretches are maximal: a
success, a change of antibody or an iteration without an alternative ends one.

:func:`lockin_stretches` finds them in a run's per-iteration arrays; the run records
count them (``lockins``, ``lockin_iterations``) and ``arbiter analyze`` describes them
(:mod:`arbiter_core.results.lockins`).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: The shortest stretch counted as a lock-in, in iterations (10 s at 0.5 s per iteration).
MIN_LENGTH = 20


class Stretch(NamedTuple):
    """One lock-in: its first iteration, its length and the antibody chosen throughout."""

    start: int
    length: int
    antibody: int


def lockin_stretches(chosen: np.ndarray, tau: np.ndarray, S1: np.ndarray,
                     min_length: int = MIN_LENGTH) -> list[Stretch]:
    """The lock-ins of one run: ``chosen`` (iterations), ``tau`` (iterations) and ``S1``
    (iterations x antibodies), in the order they happened."""
    if min_length < 1:
        raise ValueError(f"min_length: expected an integer >= 1, got {min_length!r}")
    chosen = np.asarray(chosen, dtype=np.int64)
    n = len(chosen)
    if n == 0:
        return []
    tau, S1 = np.asarray(tau), np.asarray(S1)
    rows = np.arange(n)
    positive = S1 > 0
    others = positive.sum(axis=1) - positive[rows, chosen]
    ok = (tau < 0) & (others > 0)
    # a stretch starts where ok begins or the antibody changes while ok
    start = ok & np.concatenate(([True], ~ok[:-1] | (chosen[1:] != chosen[:-1])))
    out = []
    for s in np.flatnonzero(start).tolist():
        e = s + 1
        while e < n and ok[e] and chosen[e] == chosen[s]:
            e += 1
        if e - s >= min_length:
            out.append(Stretch(s, e - s, int(chosen[s])))
    return out


def lockin_counts(chosen: np.ndarray, tau: np.ndarray, S1: np.ndarray,
                  min_length: int = MIN_LENGTH) -> tuple[int, int]:
    """(number of lock-ins, iterations spent in them) of one run."""
    found = lockin_stretches(chosen, tau, S1, min_length)
    return len(found), sum(s.length for s in found)
