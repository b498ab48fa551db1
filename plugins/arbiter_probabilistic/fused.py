"""The probabilistic arbiters (R1-R9, RL only) in a compiled episode (:mod:`arbiter_core.fused`).

:func:`arbiter_select` draws from the episode's arbiter generator exactly what
:meth:`ProbabilisticArbiter.select` draws (numba's ``Generator.random`` is numpy's stream),
in the same order, so both choose the same antibodies.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from arbiter_core.fused import FusedPart
from arbiter_core.kernels import jitable

#: The attributes of a ProbabilisticArbiter the compiled part reproduces.
KNOWN = frozenset({"_condition", "_cases", "_first", "_stall", "_min_n", "_min_n_path", "_valid", "_config",
                   "_prev"})
ALWAYS, RL, STALL = 0, 1, 2
RANKED, UNIFORM, ROULETTE = 0, 1, 2


def arbiter_part(arbiter: Any, n_antibodies: int, n_antigens: int) -> FusedPart | None:
    """The cases as arrays (mode, mu, cumulative rank weights), the stall antigens, the state."""
    if not set(vars(arbiter)) <= KNOWN or n_antibodies < arbiter._min_n:
        return None
    cases = arbiter._cases
    width = max(max(len(c[1]) for c in cases), 1)
    cum = np.zeros((len(cases), width))
    lengths = np.zeros(len(cases), dtype=np.int64)
    for k, (_, weights, _, _) in enumerate(cases):
        cum[k, :len(weights)] = weights
        lengths[k] = len(weights)
    first = next((k for k, c in enumerate(cases) if c is arbiter._first), 0)
    ints = np.array([arbiter._condition, first, -1 if arbiter._prev is None else arbiter._prev], dtype=np.int64)
    stall = np.array([j in arbiter._stall for j in range(n_antigens)], dtype=np.bool_)
    state = (ints, np.array([c[0] for c in cases], dtype=np.int64), np.array([c[2] for c in cases]), cum, lengths,
             stall, np.zeros(n_antibodies, dtype=np.bool_))

    def finish() -> None:
        arbiter._prev = None if ints[2] < 0 else int(ints[2])

    return FusedPart(functions={"arbiter_select": arbiter_select}, state=state, finish=finish)


@jitable
def _ranked(S1, k, taken):
    """The antibody of rank k by S1 (descending, lowest index on ties: immune.ranked)."""
    for i in range(len(taken)):
        taken[i] = False
    best = 0
    for _ in range(k + 1):
        best = -1
        for i in range(len(S1)):
            if not taken[i] and (best < 0 or S1[i] > S1[best]):
                best = i
        taken[best] = True
    return best


@jitable
def _case(A, dominant, last_tau):
    ints, stall = A[0], A[5]
    if ints[0] == ALWAYS:
        return 0
    if ints[0] == STALL:
        prev = ints[2]
        ints[2] = dominant
        return 0 if (stall[dominant] or (prev >= 0 and stall[prev])) else 1
    if last_tau != last_tau:
        return ints[1]
    return 0 if last_tau > 0 else 1


@jitable
def arbiter_select(A, P, I, C, S1, dominant, presenting, last_tau, rng):
    """Alpha by S1 (Eq. 6), then alpha or an alternative with the current case's probabilities."""
    u = rng.random()
    c = _case(A, dominant, last_tau)
    mode, mu, cum, n, taken = A[1][c], A[2][c], A[3][c], A[4][c], A[6]
    if mode == RANKED:
        k = 0
        while k < n and cum[k] <= u:
            k += 1
        alpha = _ranked(S1, 0, taken)
        return (alpha, alpha, 0) if k == 0 else (alpha, _ranked(S1, k, taken), 0)
    alpha = _ranked(S1, 0, taken)
    if u >= mu:
        return alpha, alpha, 0
    N = len(S1)
    if mode == ROULETTE:                                   # Eq. 15 on P[:, d], alpha excluded
        w = np.empty(N)
        for i in range(N):
            w[i] = P[i, dominant] if i != alpha else 0.0
        for i in range(1, N):
            w[i] += w[i - 1]
        total = w[N - 1]
        if total > 0.0:
            x = rng.random() * total
            j = 0
            while j < N and w[j] <= x:
                j += 1
            return alpha, j, 0
    k = int(rng.random() * (N - 1))                       # uniform over the N - 1 others
    return alpha, k + (1 if k >= alpha else 0), 0
