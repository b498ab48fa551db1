"""The idiotypic arbiter in a compiled episode (:mod:`arbiter_core.fused`): alpha from the
episode's S1 (Eq. 6), then Eqs. 7-13 by :func:`arbiter_core.immune.network_step`, as
:meth:`IdiotypicArbiter.choose` runs them."""
from __future__ import annotations

from typing import Any

import numpy as np

from arbiter_core.fused import OVERFLOW, FusedPart
from arbiter_core.immune import network_step, stimulation_code
from arbiter_core.kernels import jitable

#: The attributes of an IdiotypicArbiter that the compiled step reproduces; an arbiter with any
#: other (an option added since) stays on the plugin path.
KNOWN = frozenset({"b", "k1", "k2", "step", "total", "stimulation", "_memory_sum", "_steps"})


def arbiter_part(arbiter: Any, n_antibodies: int, n_antigens: int) -> FusedPart | None:
    """``arbiter``'s parameters, memory-share sum and work arrays; None for an option it does not know."""
    if not set(vars(arbiter)) <= KNOWN:
        return None
    total = float(n_antibodies if arbiter.total is None else arbiter.total)
    f = np.array([arbiter.b, arbiter.k1, arbiter.k2, arbiter.step, total])
    reading = np.array([stimulation_code(arbiter.stimulation)], dtype=np.int64)   # Eq. 8's reading
    memory = np.array([arbiter._memory_sum, float(arbiter._steps)])
    state = (f, memory, np.zeros((4, n_antibodies)), reading)

    def finish() -> None:
        arbiter._memory_sum, arbiter._steps = float(memory[0]), int(memory[1])

    return FusedPart(functions={"arbiter_select": arbiter_select}, state=state, finish=finish)


@jitable
def arbiter_select(A, P, I, C, S1, dominant, presenting, last_tau, rng):
    """Eqs. 6-13: alpha the first antibody of highest S1, the concentrations updated in place,
    (alpha, beta, status)."""
    f, memory, out, reading = A
    alpha = 0
    for i in range(1, len(S1)):
        if S1[i] > S1[alpha]:
            alpha = i
    beta, share, ok = network_step(P, I, C, S1, alpha, f[0], f[1], f[2], f[3], f[4], reading[0], out)
    if not ok:
        return alpha, beta, OVERFLOW
    for i in range(len(C)):
        C[i] = out[3, i]
    memory[0] += share
    memory[1] += 1.0
    return alpha, beta, 0
