"""Tables as Markdown and CSV: one writer, one way to print a number and a missing value.

A missing value (None, NaN, inf) is :data:`MISSING` in Markdown and an empty field in
CSV. Numbers print with the digits given per column, else rounded (:func:`fmt`).
Tables 5 and 6 are :func:`table5_markdown` and :func:`table6_markdown`; a sweep's tables
lead with its axes (:func:`axes_markdown`, :func:`axes_csv`).
"""
from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

#: How a missing value reads in a Markdown (or HTML) table.
MISSING = "n/a"
TABLE5_COLUMNS = [("stage", "Stage"), ("world", "World"), ("system", "System"), ("T", "T"),
                  ("stalls", "σ"), ("F", "F"), ("mu_pct", "μ (%)"), ("good_pct", "Good (%)"),
                  ("bad_pct", "Bad (%)"), ("completed_pct", "Completed (%)"), ("n", "n")]
TABLE6_COLUMNS = [("stage", "Stage"), ("world", "World"), ("system", "System"), ("T", "T"),
                  ("stalls", "σ"), ("F", "F"), ("T_holm", "T (Holm)"), ("stalls_holm", "σ (Holm)"),
                  ("F_holm", "F (Holm)")]
#: Table 5's extra columns, after the arbiters' statistics: the difference rate in stall and
#: free iterations (mean per run), the stall effect mu_stall / mu_free pooled over iterations
#: and as a mean per run (:mod:`arbiter_core.results.stall_effect`), and the lock-ins
#: (:mod:`arbiter_core.lockins`) summed over the runs.
TABLE5_EXTRA_COLUMNS = [("mu_stall_pct", "μ stall (%)"), ("mu_free_pct", "μ free (%)"),
                        ("stall_ratio", "stall / free"), ("stall_ratio_run", "stall / free per run"),
                        ("lockins", "Lock-ins")]
#: Table 5's columns that carry an interval (``<key>_ci``; in CSV ``<key>_low``, ``<key>_high``).
INTERVAL_KEYS = ("T", "stalls", "F", "mu_pct", "good_pct", "bad_pct", "completed_pct", "stall_ratio",
                 "stall_ratio_run")
#: Table 5's digits per column.
TABLE5_DIGITS = {"T": 0, "stalls": 1, "F": 0, "mu_pct": 0, "good_pct": 0, "bad_pct": 0, "completed_pct": 0,
                 "mu_stall_pct": 0, "mu_free_pct": 0, "stall_ratio": 2, "stall_ratio_run": 2, "lockins": 0}
#: Table 6's digits: significance levels to one decimal.
TABLE6_DIGITS = {k: 1 for k, _ in TABLE6_COLUMNS}
TEXT_KEYS = ("stage", "world", "system")


def fmt(value: Any, digits: int | None = 1) -> str:
    """A table cell: :data:`MISSING` for None or a non-finite number; a float with
    ``digits`` decimals (``digits`` None: whole above 100, else 3 significant digits)."""
    if value is None:
        return MISSING
    if isinstance(value, float):
        if not math.isfinite(value):
            return MISSING
        if digits is None:
            return f"{value:.0f}" if abs(value) >= 100 else f"{value:.3g}"
        return f"{value:.{digits}f}"
    return str(value)


def fmt_p(p: float | None) -> str:
    """A p-value: three decimals, ``< 0.001`` below that, :data:`MISSING` when undefined."""
    if p is None or not math.isfinite(p):
        return MISSING
    return f"{p:.3f}" if p >= 0.001 else "< 0.001"


def fmt_interval(ci: Any, digits: int) -> str | None:
    """``[low, high]`` of a (low, high) pair; ``None`` when ``ci`` is not one."""
    if not isinstance(ci, (list, tuple)) or len(ci) != 2:
        return None
    low, high = (None if v is None else float(v) for v in ci)
    return f"[{fmt(low, digits)}, {fmt(high, digits)}]"


def fmt_ci(value: Any, ci: Sequence[float] | None, digits: int) -> str:
    """``mean [low, high]``, or the mean alone when there is no interval."""
    text = fmt(value, digits)
    interval = fmt_interval(ci, digits)
    return text if interval is None or value is None else f"{text} {interval}"


def grid_markdown(heads: Sequence[str], rows: Sequence[Sequence[str]], right: Iterable[int] = ()) -> str:
    """A Markdown table of ready cells: ``heads``, then ``rows``; the columns at the indices
    ``right`` right-aligned (numbers), the others left."""
    right = set(right)
    lines = ["| " + " | ".join(heads) + " |",
             "|" + "|".join("---:" if i in right else "---" for i in range(len(heads))) + "|"]
    lines += ["| " + " | ".join(cells) + " |" for cells in rows]
    return "\n".join(lines) + "\n"


def markdown_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[tuple[str, str]],
                   digits: Mapping[str, int], intervals: Sequence[str] = ()) -> str:
    """Rows as Markdown, ``columns`` as (key, heading); stage and world shown once per
    stage; the keys in ``intervals`` as ``mean [low, high]`` from ``<key>_ci``."""
    body = []
    last_stage = None
    for r in rows:
        cells = []
        for k, _ in columns:
            v = r.get(k)
            if k in ("stage", "world") and r.get("stage") == last_stage:
                cells.append("")
            elif k in intervals:
                cells.append(fmt_ci(v, r.get(f"{k}_ci"), digits.get(k, 1)))
            else:
                cells.append(fmt(v, digits.get(k, 1)))
        last_stage = r.get("stage")
        body.append(cells)
    return grid_markdown([h for _, h in columns], body, [i for i, (k, _) in enumerate(columns) if k not in TEXT_KEYS])


def labelled(rows: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The rows with a baseline system's label marked ``(baseline)`` (a fixed policy, no competitor)."""
    return [{**r, "system": f"{r['system']} (baseline)"} if r.get("baseline") else r for r in rows]


#: Digits of the arbiters' own statistics in the tables.
STATISTIC_DIGITS = 3


def statistic_names(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The names of the arbiters' ``statistics()`` figures the rows carry (under ``statistics``), in order."""
    return list(dict.fromkeys(n for r in rows for n in r.get("statistics") or {}))


def table5_view(rows: Sequence[Mapping[str, Any]], headings: Mapping[str, str] | None = None
                ) -> tuple[list[dict[str, Any]], list[tuple[str, str]], dict[str, int]]:
    """Table 5 as every writer shows it (Markdown, the terminal, HTML): the rows with a
    baseline's label marked, n as ``n of planned`` where fewer runs finished than planned and
    the arbiters' statistics as columns; the columns (a statistic under the heading its
    arbiter declares, ``headings``, else its name) and the digits."""
    names = statistic_names(rows)
    headings = headings or {}
    rows = [{**r, "n": f"{r['n']} of {r['planned']}"} if r.get("planned") not in (None, r.get("n")) else r
            for r in rows]
    rows = [{**r, **(r.get("statistics") or {})} for r in labelled(rows)]
    columns = [*TABLE5_COLUMNS, *((n, headings.get(n, n)) for n in names), *TABLE5_EXTRA_COLUMNS]
    return rows, columns, {**TABLE5_DIGITS, **dict.fromkeys(names, STATISTIC_DIGITS)}


def table5_markdown(rows: Sequence[Mapping[str, Any]], headings: Mapping[str, str] | None = None) -> str:
    """Table 5: means of T, sigma, F, mu (%) and good/bad run percentages per system and
    stage, each as ``mean [low, high]`` with its interval; a column per arbiter statistic
    (:func:`table5_view`)."""
    shown, columns, digits = table5_view(rows, headings)
    return markdown_table(shown, columns, digits, INTERVAL_KEYS)


def table6_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """Table 6: significance levels 100 (1 - p) of each system against the reference,
    raw and Holm-corrected across the systems of the stage."""
    return markdown_table(labelled(rows), TABLE6_COLUMNS, TABLE6_DIGITS)


def table5_csv_keys() -> list[str]:
    """table5.csv's columns: Table 5's, each interval as ``<key>_low, <key>_high`` after its mean."""
    keys = []
    for k, _ in [*TABLE5_COLUMNS, *TABLE5_EXTRA_COLUMNS]:
        keys += [k, f"{k}_low", f"{k}_high"] if k in INTERVAL_KEYS else [k]
    return keys + ["planned"]


def interval_columns(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Rows with each ``<key>_ci`` of :data:`INTERVAL_KEYS` split into ``<key>_low`` and ``<key>_high``,
    and the arbiters' statistics (``statistics``) as columns of their own."""
    out = []
    for r in rows:
        flat = {**r, **(r.get("statistics") or {})}
        for k in INTERVAL_KEYS:
            ci = r.get(f"{k}_ci")
            flat[f"{k}_low"], flat[f"{k}_high"] = (None, None) if ci is None else ci
        out.append(flat)
    return out


def csv_text(rows: Sequence[Mapping[str, Any]], keys: Sequence[str], lead: Sequence[Sequence[str]] = ()) -> str:
    """Rows as CSV with header ``keys``; a missing value is an empty field. ``lead`` holds
    one list of leading cells per row (a sweep's axis values), its header in ``keys``."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    skip = len(lead[0]) if lead else 0
    for i, r in enumerate(rows):
        head = list(lead[i]) if lead else []
        w.writerow(head + ["" if r.get(k) is None else r.get(k) for k in keys[skip:]])
    return buf.getvalue()


def axes_markdown(axes: Sequence[str], axis_values: Sequence[Sequence[str]], rows: Sequence[Mapping[str, Any]],
                  columns: Sequence[str], *, headings: Mapping[str, str] | None = None,
                  digits: Mapping[str, int] | None = None) -> str:
    """A sweep's rows as Markdown: the axes (``axis_values`` per row, as in cell ids), then
    ``columns`` titled by ``headings``. A column in ``digits`` is right-aligned with that
    many decimals; other numbers are rounded by :func:`fmt`."""
    headings, digits = headings or {}, digits or {}
    body = [list(values) + [fmt(r.get(k), digits.get(k)) for k in columns] for values, r in zip(axis_values, rows)]
    return grid_markdown([*axes, *(headings.get(k, k) for k in columns)], body,
                         [len(axes) + i for i, k in enumerate(columns) if k in digits])
