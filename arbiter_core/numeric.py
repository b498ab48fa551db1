"""Small numeric helpers shared by plugins and reports."""
from __future__ import annotations

import numpy as np


def standardize(x: np.ndarray) -> np.ndarray:
    """``x`` standardised, (x - mean) / sd (population sd); zeros where ``x`` is constant
    (all equal, or sd at most 1e-12)."""
    x = np.asarray(x, dtype=float)
    sd = x.std()
    return (x - x.mean()) / sd if sd > 1e-12 and np.ptp(x) > 0 else np.zeros_like(x)
