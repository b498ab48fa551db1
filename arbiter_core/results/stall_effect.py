"""The stall effect: how much more often the chosen antibody differs from alpha in stalls.

The paper's premise (Sections 3 and 6) is that the idiotypic difference rate rises to
about 30 % in stall conditions against 21 % overall. Its measure here is the ratio
``mu_stall / mu_free`` of the difference rate (chosen != alpha) in stall iterations (a
stall antigen presents) to the rate in free iterations, two ways:

* **pooled** over iterations: (stall iterations that differ / stall iterations) over
  (free iterations that differ / free iterations), all runs of a group together;
* **per run**: the mean over runs of each run's own ratio, over the runs where it is
  defined (at least one stall iteration and a free rate above 0).

Each carries a seeded percentile bootstrap interval over runs (the pooled ratio is
recomputed on each resample of the runs). None where undefined: no stall or no free
iteration, or no free iteration that differs.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.results.intervals import bootstrap_mean_ci

#: The keys this module adds to a group's statistics.
KEYS = ("stall_ratio", "stall_ratio_run")


def stall_counts(record: Mapping[str, Any]) -> tuple[float, float, float, float] | None:
    """(stall iterations, stall differing, free iterations, free differing) of a record;
    None when it does not say."""
    ns, nf = record.get("stall_iterations"), record.get("free_iterations")
    if ns is None or nf is None:
        return None
    rs, rf = record.get("mu_rate_stall"), record.get("mu_rate_free")
    return (float(ns), round(float(rs) * ns) if rs is not None else 0.0,
            float(nf), round(float(rf) * nf) if rf is not None else 0.0)


def run_stall_ratio(record: Mapping[str, Any]) -> float | None:
    """One run's ``mu_rate_stall / mu_rate_free``; None where either is undefined or the free rate is 0."""
    rs, rf = record.get("mu_rate_stall"), record.get("mu_rate_free")
    if rs is None or rf is None or not record.get("stall_iterations") or float(rf) <= 0:
        return None
    return float(rs) / float(rf)


def _pooled(counts: np.ndarray) -> float | None:
    ns, ds, nf, df = counts.sum(axis=0)
    if ns <= 0 or nf <= 0 or df <= 0:
        return None
    return float((ds / ns) / (df / nf))


def pooled_stall_ratio(records: Sequence[Mapping[str, Any]]) -> float | None:
    """The stall rate over the free rate, each pooled over the iterations of ``records``."""
    counts = [c for c in map(stall_counts, records) if c is not None]
    return _pooled(np.array(counts, float)) if counts else None


def pooled_ci(counts: np.ndarray, *, confidence: float, n_boot: int, seed: int) -> list[float] | None:
    """Percentile bootstrap interval of the pooled ratio over runs (``counts``: one row of
    :func:`stall_counts` per run; resamples where it is undefined are dropped); None when
    the ratio is undefined on the sample."""
    point = _pooled(counts)
    if point is None:
        return None
    if len(counts) < 2:
        return [point, point]
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(counts), size=(n_boot, len(counts)))
    sums = counts[picks].sum(axis=1)                        # n_boot x 4
    ok = (sums[:, 0] > 0) & (sums[:, 2] > 0) & (sums[:, 3] > 0)
    if not ok.any():
        return None
    s = sums[ok]
    ratios = (s[:, 1] / s[:, 0]) / (s[:, 3] / s[:, 2])
    low, high = np.quantile(ratios, [(1 - confidence) / 2, (1 + confidence) / 2])
    return [min(float(low), point), max(float(high), point)]


def stall_effect(records: Sequence[Mapping[str, Any]], *, intervals: bool = True, confidence: float = 0.95,
                 n_boot: int = 2000, seed: int = 0) -> dict[str, Any]:
    """``stall_ratio`` (pooled) and ``stall_ratio_run`` (mean per run) of a group of runs, with
    ``stall_ratio_runs`` (runs where a run's ratio is defined) and, with ``intervals``,
    ``<key>_ci`` ([low, high] or None)."""
    counts = np.array([c for c in map(stall_counts, records) if c is not None], float).reshape(-1, 4)
    per_run = [v for v in map(run_stall_ratio, records) if v is not None]
    out: dict[str, Any] = {"stall_ratio": _pooled(counts) if len(counts) else None,
                           "stall_ratio_run": float(np.mean(per_run)) if per_run else None,
                           "stall_ratio_runs": len(per_run)}
    if intervals:
        out["stall_ratio_ci"] = (pooled_ci(counts, confidence=confidence, n_boot=n_boot, seed=seed)
                                 if len(counts) else None)
        ci = bootstrap_mean_ci(per_run, confidence=confidence, n_boot=n_boot, seed=seed + 1)
        out["stall_ratio_run_ci"] = None if ci is None else list(ci)
    return out
