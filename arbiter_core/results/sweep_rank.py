"""Reading a sweep's rows: where the reference system ranks in each cell, and which
cells come closest to target values (a calibration).

Both work on the rows of ``sweep.csv`` (:func:`arbiter_core.views.sweep_report.sweep_rows`).

* :func:`reference_ranks`: per (cell, stage) with more than one system, the rank of
  the experiment's reference system by mean F among the stage's systems (1 = lowest
  mean F, the best), with the best system; written to ``sweep_ranks.csv``.
* :func:`target_distances`: with ``report: {targets: {system: S, stage: ST, values:
  {metric: target, ...}}}``, per cell the distance of system S's row in stage ST to the
  targets, sum over metrics of |value - target| / |target| (or / the metric's spread);
  cells sorted by it, written to ``sweep_targets.csv``; with ``targets: {system: S,
  stages: {ST: {values, require}, ...}}`` the stages' distances add up per cell. The
  calibration study (examples/calibration.yaml) uses it to fix the readings the paper
  leaves open from the paper's own numbers for I_D alone.
* :func:`requirement_failures`: per requirement of the targets, how many cells fail it
  and the value that came closest to its bounds; :func:`failures_by_axis`: the same count
  per value of each axis, so that a study no cell passes says which requirement fails where.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.experiments.sweep import format_value
from arbiter_core.results.tables import axes_markdown, csv_text

RANK_COLUMNS = ("stage", "world", "reference", "rank", "systems", "reference_F", "reference_completed_pct",
                "best", "best_F")
#: The columns of sweep_targets.csv before the target metrics.
TARGET_COLUMNS = ("rank", "stage", "system", "feasible", "distance")


def reference_ranks(axes: Sequence[str], rows: Sequence[Mapping[str, Any]],
                    references: Mapping[str, str]) -> list[dict[str, Any]]:
    """Per (cell, stage) with the reference and at least one other system: the
    reference's rank by mean F (1 = best; ties share the better rank).
    ``references`` maps a cell key (the axis values joined) to its reference label."""
    groups: dict[tuple, list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault((_key(axes, r), r["stage"]), []).append(r)
    out = []
    for (key, stage), rs in groups.items():
        ref = references.get(key)
        mine = next((r for r in rs if r["system"] == ref), None)
        if mine is None or len(rs) < 2 or mine["F"] is None:
            continue
        scored = [r for r in rs if r["F"] is not None]
        best = min(scored, key=lambda r: r["F"])
        out.append({**{a: mine[a] for a in axes}, "stage": stage, "world": mine["world"], "reference": ref,
                    "rank": 1 + sum(1 for r in scored if r["F"] < mine["F"]), "systems": len(scored),
                    "reference_F": mine["F"], "reference_completed_pct": mine["completed_pct"],
                    "best": best["system"], "best_F": best["F"]})
    return out


def target_distances(axes: Sequence[str], rows: Sequence[Mapping[str, Any]], targets: Mapping[str, Any],
                     samples: Sequence[Mapping[str, Any]] | None = None) -> list[dict[str, Any]]:
    """The cells ranked by their distance to ``targets``: :func:`stage_target_distances`, or
    with ``targets["stages"]`` (one set of values and requirements per stage)
    :func:`multi_stage_distances`."""
    if targets.get("stages"):
        return multi_stage_distances(axes, rows, targets, samples)
    return stage_target_distances(axes, rows, targets, samples)


def target_columns(targets: Mapping[str, Any]) -> list[str]:
    """The columns of sweep_targets.csv (:func:`target_distances`' rows) after the axes."""
    if not targets.get("stages"):
        return [*TARGET_COLUMNS, *targets["values"]]
    cols = ["rank", "system", "feasible", "failed", "distance"]
    for stage, t in targets["stages"].items():
        cols += [f"{stage}.distance", *(f"{stage}.{m}" for m in dict.fromkeys([*t["values"], *t["require"]]))]
    return cols


def multi_stage_distances(axes: Sequence[str], rows: Sequence[Mapping[str, Any]], targets: Mapping[str, Any],
                          samples: Sequence[Mapping[str, Any]] | None = None) -> list[dict[str, Any]]:
    """One row per cell: ``distance`` the sum over the stages of each stage's distance
    (:func:`stage_target_distances`, every stage's scales its own), ``feasible`` when every
    stage's requirements hold, ``failed`` the requirements that do not (``STAGE.metric``);
    each stage's distance and metric values as ``STAGE.distance`` and ``STAGE.metric``.
    A cell without a row in some stage is infeasible with an infinite distance."""
    cells: dict[tuple, dict[str, Any]] = {}
    for stage, t in targets["stages"].items():
        one = {"system": targets["system"], "stage": stage, "values": t["values"],
               "scale": targets.get("scale", "relative"), "require": t["require"]}
        for r in stage_target_distances(axes, rows, one, samples):
            key = _key(axes, r)
            row = next(x for x in rows if x["system"] == targets["system"] and x["stage"] == stage
                       and _key(axes, x) == key)
            cell = cells.setdefault(key, {**{a: r[a] for a in axes}, "system": targets["system"],
                                          "feasible": True, "failed": [], "distance": 0.0, "stages": 0})
            cell["distance"] += r["distance"]
            cell["stages"] += 1
            cell[f"{stage}.distance"] = r["distance"]
            for m in dict.fromkeys([*t["values"], *t["require"]]):
                cell[f"{stage}.{m}"] = row.get(m)
            cell["failed"] += [f"{stage}.{m}" for m, (lo, hi) in t["require"].items() if fails(row, m, lo, hi)]
    out = []
    for cell in cells.values():
        if cell.pop("stages") < len(targets["stages"]):
            cell["distance"] = math.inf
            cell["failed"].append("missing stage")
        cell["feasible"] = not cell["failed"]
        cell["failed"] = ", ".join(cell["failed"])
        out.append(cell)
    out.sort(key=lambda x: (not x["feasible"], x["distance"]))
    for i, x in enumerate(out, 1):
        x["rank"] = i
    return out


def requirements(targets: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    """The targets' requirements by the name ``failed`` gives them (``metric``, or
    ``STAGE.metric`` with targets per stage), each with its [low, high]."""
    if targets.get("stages"):
        return {f"{stage}.{m}": tuple(b) for stage, t in targets["stages"].items() for m, b in t["require"].items()}
    return {m: tuple(b) for m, b in (targets.get("require") or {}).items()}


def requirement_failures(distances: Sequence[Mapping[str, Any]], targets: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Per requirement (in the targets' order): the cells that fail it (``failing`` of
    ``cells``; a cell without the value fails) and ``closest``, the cells' value nearest
    its [low, high] (inside it where some cell meets it), from :func:`target_distances`' rows."""
    out = []
    for name, (lo, hi) in requirements(targets).items():
        values = [float(r[name]) for r in distances if r.get(name) is not None]
        gap = [max(lo - v, v - hi, 0.0) for v in values]
        out.append({"requirement": name, "low": lo, "high": hi, "cells": len(distances),
                    "failing": sum(1 for r in distances if fails(r, name, lo, hi)),
                    "closest": values[int(np.argmin(gap))] if values else None})
    return out


def failures_by_axis(axes: Sequence[str], distances: Sequence[Mapping[str, Any]],
                     targets: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Per axis and value: its cells, how many are feasible, and how many fail each
    requirement (a column per requirement, named as :func:`requirements` names it)."""
    need = requirements(targets)
    out = []
    for a in axes:
        for value in dict.fromkeys(format_value(r[a]) for r in distances):
            mine = [r for r in distances if format_value(r[a]) == value]
            out.append({"axis": a, "value": value, "cells": len(mine),
                        "feasible": sum(1 for r in mine if r.get("feasible")),
                        **{n: sum(1 for r in mine if fails(r, n, lo, hi)) for n, (lo, hi) in need.items()}})
    return out


def fails(row: Mapping[str, Any], name: str, low: float, high: float) -> bool:
    """Whether ``row`` fails the requirement ``name`` in [low, high] (a missing value fails)."""
    v = row.get(name)
    return v is None or not low <= float(v) <= high


def stage_target_distances(axes: Sequence[str], rows: Sequence[Mapping[str, Any]], targets: Mapping[str, Any],
                           samples: Sequence[Mapping[str, Any]] | None = None) -> list[dict[str, Any]]:
    """The target system's rows, feasible first, closest first: ``distance`` = sum over the
    target metrics of |value - target| / scale (inf where a metric is missing); ``feasible``:
    every metric of ``targets["require"]`` within its [low, high].

    ``scale`` is |target| (``targets["scale"]`` ``relative``) or, for ``spread``, the standard
    deviation of the metric's values over the target rows, floored at the standard error
    of one row's mean (the pooled within-row standard deviation of ``samples`` over the
    square root of the median runs per row), so that no metric dominates the distance by
    its unit and one the cells barely move cannot dominate by noise; a metric with no spread
    and no floor (every cell alike, one run each) adds 0 to every cell."""
    system, stage, values = targets["system"], targets.get("stage"), targets["values"]
    picked = [(r, None if samples is None else samples[i]) for i, r in enumerate(rows)
              if r["system"] == system and (stage is None or r["stage"] == stage)]
    scales = target_scales(picked, values, targets.get("scale", "relative"))
    require = targets.get("require") or {}
    out = []
    for r, _ in picked:
        d = 0.0
        for metric, target in values.items():
            v = r.get(metric)
            d += math.inf if v is None else (abs(float(v) - target) / scales[metric] if scales[metric] > 0
                                             else 0.0)   # a metric no cell moves ranks no cell
        feasible = not any(fails(r, m, lo, hi) for m, (lo, hi) in require.items())
        out.append({**{a: r[a] for a in axes}, "stage": r["stage"], "system": system, "feasible": feasible,
                    "distance": d, **{m: r.get(m) for m in dict.fromkeys([*values, *require])}})
    out.sort(key=lambda x: (not x["feasible"], x["distance"]))
    for i, x in enumerate(out, 1):
        x["rank"] = i
    return out


def target_scales(picked: Sequence[tuple[Mapping[str, Any], Mapping[str, Any] | None]],
                  values: Mapping[str, float], how: str) -> dict[str, float]:
    """Each target metric's scale (see :func:`target_distances`)."""
    if how == "relative":
        return {m: abs(t) for m, t in values.items()}
    out = {}
    for metric in values:
        means = np.array([float(r[metric]) for r, _ in picked if r.get(metric) is not None])
        spread = float(means.std(ddof=1)) if len(means) > 1 else 0.0
        runs = [np.asarray(s[metric], float) for _, s in picked if s is not None and len(s.get(metric) or []) > 1]
        floor = 0.0
        if runs:
            pooled = math.sqrt(float(np.mean([x.var(ddof=1) for x in runs])))
            floor = pooled / math.sqrt(float(np.median([len(x) for x in runs])))
        out[metric] = max(spread, floor)
    return out


def table_csv(axes: Sequence[str], rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    """Rows as CSV: the axes (as in cell ids), then ``columns``; empty for None."""
    return csv_text(rows, [*axes, *columns], lead=[_key(axes, r) for r in rows])


def table_markdown(axes: Sequence[str], rows: Sequence[Mapping[str, Any]], columns: Sequence[str], *,
                   headings: Mapping[str, str] | None = None, digits: Mapping[str, int] | None = None) -> str:
    """Rows as a Markdown table: the axes (as in cell ids), then ``columns`` (see
    :func:`arbiter_core.results.tables.axes_markdown`)."""
    return axes_markdown(axes, [_key(axes, r) for r in rows], rows, columns, headings=headings, digits=digits)


def _key(axes: Sequence[str], row: Mapping[str, Any]) -> tuple:
    return tuple(format_value(row[a]) for a in axes)
