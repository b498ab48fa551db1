"""Does an axis matter, and how does a region of the sweep compare with the rest?

Both read the rows of ``sweep.csv`` with their per-run samples
(:func:`arbiter_core.views.sweep_report.sweep_rows`), so every run counts once.

* :func:`axis_effects`: for each tested axis (``report.sweep_plot_axes`` when set,
  else every axis) and each group of the untested axes' values, stage and system, a
  Kruskal-Wallis test of the per-run values of a metric across the axis's values,
  the other tested axes pooled; ``sweep_effects.csv``. A small p says the metric
  changes with the axis.
* :func:`region_contrast`: with ``report: {sweep_region: {b: [40, 160], k1: [0.575,
  0.65]}}``, per group of the other axes' values, stage and system, the mean of each
  metric over the runs of the cells inside the region (every named axis within its
  closed range) and over those outside; ``sweep_region.csv``. Ref. [3]'s best region is
  such a box.
"""
from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.experiments.sweep import format_value

#: The metrics tested and contrasted, before the columns of the figures the arbiters declare.
EFFECT_METRICS = ("F", "T", "stalls")
EFFECT_COLUMNS = ("stage", "system", "axis", "metric", "levels", "n", "H", "p_value")
REGION_METRICS = ("F", "T", "stalls", "completed_pct")
REGION_COLUMNS = ("stage", "system", "metric", "inside", "outside", "n_inside", "n_outside")


def _group_key(row: Mapping[str, Any], group_axes: Sequence[str]) -> tuple:
    return (*(format_value(row[a]) for a in group_axes), row["stage"], row["system"])


def _values(sample: Mapping[str, Any], metric: str) -> list[float]:
    if metric == "completed_pct":
        k, n = sample["completed"]
        return [100.0] * k + [0.0] * (n - k)
    return [float(v) for v in sample[metric]]


def axis_effects(axes: Sequence[str], tested: Sequence[str], rows: Sequence[Mapping[str, Any]],
                 samples: Sequence[Mapping[str, Any]],
                 metrics: Sequence[str] = EFFECT_METRICS) -> list[dict[str, Any]]:
    """One row per (group of the untested axes, stage, system, tested axis, metric) with
    at least two levels holding runs: the levels, the runs and the Kruskal-Wallis H and p_value
    (``scipy.stats.kruskal``; H 0 and p 1 when every value is the same)."""
    from scipy import stats
    group_axes = [a for a in axes if a not in tested]
    out = []
    for axis in tested:
        groups: dict[tuple, dict[str, dict[str, list[float]]]] = {}
        for row, sample in zip(rows, samples):
            per_metric = groups.setdefault(_group_key(row, group_axes), {m: {} for m in metrics})
            for m in metrics:
                per_metric[m].setdefault(format_value(row[axis]), []).extend(_values(sample, m))
        for key, per_metric in groups.items():
            for m in metrics:
                levels = [v for v in per_metric[m].values() if v]
                if len(levels) < 2:
                    continue
                pooled = np.concatenate(levels)
                if np.ptp(pooled) == 0:
                    H, p = 0.0, 1.0
                else:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", RuntimeWarning)
                        res = stats.kruskal(*levels)
                    H, p = float(res.statistic), float(res.pvalue)
                out.append({**dict(zip(group_axes, key[:-2])), "stage": key[-2], "system": key[-1], "axis": axis,
                            "metric": m, "levels": len(levels), "n": int(pooled.size), "H": H, "p_value": p})
    return out


def in_region(row: Mapping[str, Any], region: Mapping[str, Sequence[float]]) -> bool:
    """Whether every axis named in ``region`` has a value in its closed range."""
    return all(isinstance(row[a], (int, float)) and lo <= row[a] <= hi for a, (lo, hi) in region.items())


def region_contrast(axes: Sequence[str], region: Mapping[str, Sequence[float]], rows: Sequence[Mapping[str, Any]],
                    samples: Sequence[Mapping[str, Any]],
                    metrics: Sequence[str] = REGION_METRICS) -> list[dict[str, Any]]:
    """Per (group of the axes outside ``region``, stage, system, metric): the mean of the
    per-run values inside the region and outside it, with their counts (None for none)."""
    group_axes = [a for a in axes if a not in region]
    sums: dict[tuple, dict[str, list[list[float]]]] = {}
    for row, sample in zip(rows, samples):
        side = 0 if in_region(row, region) else 1
        per_metric = sums.setdefault(_group_key(row, group_axes), {m: [[], []] for m in metrics})
        for m in metrics:
            per_metric[m][side].extend(_values(sample, m))
    out = []
    for key, per_metric in sums.items():
        for m in metrics:
            inside, outside = per_metric[m]
            if not inside and not outside:
                continue
            out.append({**dict(zip(group_axes, key[:-2])), "stage": key[-2], "system": key[-1], "metric": m,
                        "inside": float(np.mean(inside)) if inside else None,
                        "outside": float(np.mean(outside)) if outside else None,
                        "n_inside": len(inside), "n_outside": len(outside)})
    return out


def region_text(region: Mapping[str, Sequence[float]]) -> str:
    """``b in [40, 160], k1 in [0.575, 0.65]``."""
    return ", ".join(f"{a} in [{lo:g}, {hi:g}]" for a, (lo, hi) in region.items())
