"""Compiled kernels of the Pioneer's sensor models (see :mod:`arbiter_core.kernels`).

Each does what the numpy code it stands for does, in the same order, so that both give
the same bits; that code stays the oracle (``ARBITER_KERNELS=numpy``).
"""
from __future__ import annotations

from arbiter_core.kernels import jit


@jit
def noisy_ranges(r, noise, max_range, on_max, out):
    """LaserSensor.read's noise, into ``out``: r + noise (only where r < max_range unless
    ``on_max``), clipped to [0, max_range]."""
    for i in range(len(r)):
        x = r[i] + noise[i] if (on_max or r[i] < max_range) else r[i] + noise[i] * 0.0
        if x < 0.0:
            x = 0.0
        if x > max_range:
            x = max_range
        out[i] = x
