"""The table arbiter in a compiled episode (:mod:`arbiter_core.fused`), as :meth:`TableArbiter.select`."""
from __future__ import annotations

from typing import Any

import numpy as np

from arbiter_core.fused import FusedPart
from arbiter_core.kernels import jitable

#: The attributes of a TableArbiter the compiled part reproduces.
KNOWN = frozenset({"policy", "_iteration"})


def arbiter_part(arbiter: Any, n_antibodies: int, n_antigens: int) -> FusedPart | None:
    """The policy as a table (antigen x turn), its lengths and the iteration counter."""
    if not set(vars(arbiter)) <= KNOWN:
        return None
    width = max((len(v) for v in arbiter.policy.values()), default=1)
    table = np.zeros((n_antigens, width), dtype=np.int64)
    lengths = np.zeros(n_antigens, dtype=np.int64)
    for antigen, antibodies in arbiter.policy.items():
        table[antigen, :len(antibodies)] = antibodies
        lengths[antigen] = len(antibodies)
    iteration = np.array([arbiter._iteration], dtype=np.int64)

    def finish() -> None:
        arbiter._iteration = int(iteration[0])

    return FusedPart(functions={"arbiter_select": arbiter_select}, state=(table, lengths, iteration), finish=finish)


@jitable
def arbiter_select(A, P, I, C, S1, dominant, presenting, last_tau, rng):
    """Alpha by S1; the antibody the policy names for the dominant antigen, in turn."""
    table, lengths, iteration = A
    alpha = 0
    for i in range(1, len(S1)):
        if S1[i] > S1[alpha]:
            alpha = i
    k = iteration[0]
    iteration[0] = k + 1
    n = lengths[dominant]
    if n == 0:
        return alpha, alpha, 0
    return alpha, table[dominant, k % n], 0
