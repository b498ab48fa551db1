"""Uncertainty for the tables: confidence intervals and a multiple-test correction.

* :func:`mean_interval` - the interval of a mean every report gives (Table 5, a sweep's
  rows and bands, ``arbiter compare``): :func:`bootstrap_mean_ci` seeded by the one
  seed rule, :func:`ci_seed` of the experiment's seed, the stage (``CELL/STAGE`` in a
  sweep), the system and the metric; so the same runs get the same interval everywhere;
* :func:`bootstrap_mean_ci` - seeded percentile bootstrap interval of a mean;
* :func:`wilson_ci` - Wilson score interval of a binomial proportion (for the
  shares of completed, good and bad runs);
* :func:`holm` - Holm's step-down adjustment of a family of p-values (for the
  Welch tests of Table 6 across the systems of a stage).
"""
from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable, Sequence

import numpy as np

from arbiter_core.experiments.metrics import CONFIDENCE, N_BOOT


def _z(confidence: float) -> float:
    from scipy.stats import norm
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    return float(norm.ppf(1.0 - (1.0 - confidence) / 2.0))


def ci_seed(seed: int, stage: str, system: str, metric: str) -> int:
    """The bootstrap seed of one interval: the first 8 bytes of
    ``sha256(json.dumps([seed, stage, system, metric]))`` as an integer."""
    digest = hashlib.sha256(json.dumps([seed, stage, system, metric]).encode()).digest()
    return int.from_bytes(digest[:8], "big")


def stage_coordinate(stage: str, cell: str | None = None) -> str:
    """The stage as the seed rule names it: ``STAGE``, or ``CELL/STAGE`` (the cell id) in a sweep."""
    return f"{cell}/{stage}" if cell else str(stage)


def mean_interval(values: Iterable[float | None], seed: int, stage: str, system: str, metric: str, *,
                  confidence: float = CONFIDENCE, n_boot: int = N_BOOT) -> tuple[float, float] | None:
    """The interval of the mean of one (stage, system, metric)'s per-run ``values``: the
    percentile bootstrap of :func:`bootstrap_mean_ci` seeded by
    ``ci_seed(seed, stage, system, metric)``, ``seed`` the experiment's (a sweep cell's) seed
    and ``stage`` its :func:`stage_coordinate`."""
    return bootstrap_mean_ci(values, confidence=confidence, n_boot=n_boot,
                             seed=ci_seed(seed, stage, system, metric))


def bootstrap_mean_ci(values: Iterable[float | None], *, confidence: float = CONFIDENCE, n_boot: int = N_BOOT,
                      seed: int = 0) -> tuple[float, float] | None:
    """Percentile bootstrap interval of the mean of ``values`` (``None`` entries skipped).

    ``n_boot`` resamples of the values with replacement, drawn by
    ``numpy.random.default_rng(seed)``; the interval is the (1 - c)/2 and (1 + c)/2
    quantiles (linear interpolation) of the resampled means, widened if needed so it
    holds the sample mean. ``None`` when there is no value; ``(v, v)`` for one value.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    if n_boot < 1:
        raise ValueError(f"n_boot must be >= 1, got {n_boot!r}")
    x = np.array([float(v) for v in values if v is not None], float)
    if x.size == 0:
        return None
    mean = float(x.mean())
    if x.size == 1 or float(np.ptp(x)) == 0.0:
        return (mean, mean)
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(n_boot, x.size))].mean(axis=1)
    alpha = 1.0 - confidence
    low, high = np.quantile(means, [alpha / 2.0, 1.0 - alpha / 2.0])
    return (min(float(low), mean), max(float(high), mean))


def wilson_ci(k: int, n: int, *, confidence: float = CONFIDENCE) -> tuple[float, float] | None:
    """Wilson score interval of the proportion k / n (without continuity correction):
    (p + z^2/2n -/+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), z the normal
    quantile of (1 + confidence)/2. ``None`` for n = 0."""
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"need 0 <= k <= n, got k={k!r}, n={n!r}")
    z = _z(confidence)
    if n == 0:
        return None
    p = k / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return (low, high)


def holm(pvalues: Sequence[float | None]) -> list[float | None]:
    """Holm's step-down adjusted p-values, in the input order; ``None`` entries are
    kept in place and do not count in the family size m. With the m p-values sorted
    ascending, p_(i) adjusted = max over j <= i of min(1, (m - j + 1) p_(j))."""
    present = [(float(p), i) for i, p in enumerate(pvalues) if p is not None]
    for p, _ in present:
        if not 0.0 <= p <= 1.0 or math.isnan(p):
            raise ValueError(f"p-values must be in [0, 1], got {p!r}")
    m = len(present)
    out: list[float | None] = [None] * len(pvalues)
    running = 0.0
    for rank, (p, i) in enumerate(sorted(present, key=lambda t: t[0])):
        running = max(running, min(1.0, (m - rank) * p))
        out[i] = running
    return out
