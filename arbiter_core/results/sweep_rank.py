"""Reading a sweep's rows: where the reference system ranks in each cell, and which
cells come closest to target values (a calibration).

Both work on the rows of ``sweep.csv`` (:func:`arbiter_core.views.sweep_report.sweep_rows`).

* :func:`reference_ranks`: per (cell, stage) with more than one system, the rank of
  the experiment's reference system by mean F among the stage's systems (1 = lowest
  mean F, the best), with the best system; written to ``sweep_ranks.csv``.
* :func:`target_distances`: with ``report: {targets: {system: S, stage: ST, values:
  {metric: target, ...}}}``, per cell the distance of system S's row in stage ST to the
  targets, sum over metrics of |value - target| / |target|; cells sorted by it, written
  to ``sweep_targets.csv``. The study of issue 11 uses it to fix the readings the paper
  leaves open from the paper's own numbers for I_D alone.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from arbiter_core.experiments.sweep import format_value
from arbiter_core.results.tables import axes_markdown, csv_text

RANK_COLUMNS = ("stage", "world", "reference", "rank", "systems", "reference_F", "reference_completed_pct",
                "best", "best_F")
#: The columns of sweep_targets.csv before the target metrics.
TARGET_COLUMNS = ("rank", "stage", "system", "distance")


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


def target_distances(axes: Sequence[str], rows: Sequence[Mapping[str, Any]],
                     targets: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The target system's rows, closest first: ``distance`` = sum over the target
    metrics of |value - target| / |target| (inf where a metric is missing)."""
    system, stage, values = targets["system"], targets.get("stage"), targets["values"]
    out = []
    for r in rows:
        if r["system"] != system or (stage is not None and r["stage"] != stage):
            continue
        d = 0.0
        for metric, target in values.items():
            v = r.get(metric)
            d += math.inf if v is None else abs(float(v) - target) / abs(target)
        out.append({**{a: r[a] for a in axes}, "stage": r["stage"], "system": system, "distance": d,
                    **{m: r.get(m) for m in values}})
    out.sort(key=lambda x: x["distance"])
    for i, x in enumerate(out, 1):
        x["rank"] = i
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
