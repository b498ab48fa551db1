"""The Pioneer sensor models' kernels (:mod:`arbiter_core.kernels`): a numpy oracle and its compiled twin."""
from __future__ import annotations

import numpy as np

from arbiter_core.kernels import kernel


def noisy_ranges_numpy(r, noise, max_range, on_max, out):
    """The laser's noisy ranges into ``out``: r + noise (only where r < max_range unless
    ``on_max``), clipped to [0, max_range]."""
    x = r + noise if on_max else r + noise * (r < max_range)
    np.maximum(x, 0.0, out=x)
    np.minimum(x, max_range, out=out)


@kernel(oracle=noisy_ranges_numpy)
def noisy_ranges(r, noise, max_range, on_max, out):
    """:func:`noisy_ranges_numpy` one range at a time."""
    for i in range(len(r)):
        x = r[i] + noise[i] if (on_max or r[i] < max_range) else r[i] + noise[i] * 0.0
        if x < 0.0:
            x = 0.0
        if x > max_range:
            x = max_range
        out[i] = x
