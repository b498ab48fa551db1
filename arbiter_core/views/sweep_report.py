"""A sweep's report: ``sweep.csv``, ``summary.json``, ``report.md`` and the sweep plots.

One row per (cell, stage, system), in the cells' product order (the axes and their
values as written), then the stages and systems in the order of the file. By
default each cell's stages are scored on their own: phi, and so F, comes from the
runs of that cell's stage alone (Eqs. 16-17), as if the cell were an experiment of
its own. With ``report: {sweep_phi: stage}`` phi is pooled over every cell's runs of
the stage, as the paper pools it over all systems, so that F compares across cells
(with one system per stage and phi per cell, mean F is mean T).
"""
from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.experiments.provenance import provenance_lines
from arbiter_core.experiments.report_keys import FIGURE_SUFFIX, SWEEP_METRICS
from arbiter_core.results.files import json_default, write_text
from arbiter_core.experiments.metrics import CONFIDENCE, N_BOOT, phi_of
from arbiter_core.results.intervals import stage_coordinate
from arbiter_core.results.stall_effect import run_stall_ratio, stall_counts
from arbiter_core.results.stats import stage_metrics
from arbiter_core.experiments.sweep import cell_key, csv_columns, format_value
from arbiter_core.figures import RunFigure
from arbiter_core.results.declared import declared_figures, figure_samples, union
from arbiter_core.results.sweep_effects import (EFFECT_COLUMNS, EFFECT_METRICS, REGION_COLUMNS, REGION_METRICS,
                                                axis_effects, region_contrast, region_text)
from arbiter_core.results.sweep_rank import (RANK_COLUMNS, failures_by_axis, reference_ranks, requirement_failures,
                                             table_csv, table_markdown, target_columns, target_distances)

#: Digits of n and each metric in report.md (sweep.csv keeps full precision).
#: A declared figure's column (``<name>_pct``) shows one decimal, under its heading and ``(%)``.
SWEEP_DIGITS = {"n": 0, "completed_pct": 0, "T": 1, "stalls": 2, "F": 1, "mu_pct": 1, "stall_ratio": 2,
                "stall_ratio_run": 2, "lockins": 0}
SWEEP_HEADINGS = {"stage": "Stage", "world": "World", "system": "System", "n": "n", "completed_pct": "Completed (%)",
                  "T": "T", "stalls": "σ", "F": "F", "mu_pct": "μ (%)",
                  "stall_ratio": "stall / free", "stall_ratio_run": "stall / free per run", "lockins": "Lock-ins"}
#: Largest number of rows report.md shows as a table (the CSV always has all).
MAX_TABLE_ROWS = 120


def sweep_run_figures(config: Mapping[str, Any]) -> tuple[dict[str, dict[str, tuple[RunFigure, ...]]], list[RunFigure]]:
    """Per cell id, per system label, the figures its arbiter declares; and every figure of the
    sweep once, in order: each gives sweep.csv a column ``<name>_pct``."""
    by_cell = {c["id"]: declared_figures(c, c["config"]) for c in config["cells"]}
    return by_cell, union(by_cell.values())


def figure_columns(figures: Sequence[RunFigure]) -> list[str]:
    """The sweep.csv columns of the figures: ``<name>_pct``."""
    return [f"{f.name}{FIGURE_SUFFIX}" for f in figures]


def sweep_rows(meta: Mapping[str, Any],
               records: Sequence[Mapping[str, Any]]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The rows of sweep.csv and, for each row, its per-run samples (for intervals):
    ``completed`` as ``(k, n)``, every other metric as the list of per-run values in
    the metric's unit (percent for the ``_pct`` metrics), empty where it does not apply
    (a figure the system's arbiter does not declare); ``seed_key`` is ``[seed, "CELL/STAGE",
    system]``, the cell's seed and the row, from which each interval's bootstrap seed is
    derived (:func:`~arbiter_core.results.intervals.mean_interval`).

    A run belongs to the cell its record names (``record["cell"]``), compared value by
    value as in cell ids, so no cell id being a prefix of another can mix cells."""
    config = meta["config"]
    by_cell = records_by_cell(config, records)
    records = [r for rs in by_cell.values() for r in rs]
    declared, every = sweep_run_figures(config)
    names = {f.name for f in every}
    rows: list[dict[str, Any]] = []
    samples: list[dict[str, Any]] = []
    pooled = (config.get("report") or {}).get("sweep_phi", "cell") == "stage"
    stage_phi = {name: phi_of(np.array([float(r["T"]) for r in rs]), np.array([float(r["stalls"]) for r in rs]))
                 for name, rs in _by_stage(records).items()} if pooled else {}
    for cell in config["cells"]:
        cfg = cell["config"]
        for st in cfg["stages"]:
            rs = [r for r in by_cell[cell["id"]] if r["stage"] == st["name"]]
            if not rs:
                continue
            m = stage_metrics(rs, list(cfg["systems"]), phi=stage_phi.get(st["name"]), intervals=False)
            F_of = {run["run_id"]: run["F"] for run in m["runs"]}
            for label, s in m["systems"].items():
                srs = [r for r in rs if r["system"] == label]
                figures = figure_samples(srs, every, declared[cell["id"]].get(label, ()))
                sample = {
                    "completed": (sum(bool(r["completed"]) for r in srs), len(srs)),
                    "T": [float(r["T"]) for r in srs], "stalls": [float(r["stalls"]) for r in srs],
                    "F": [F_of[r["run_id"]] for r in srs], "mu_pct": [100.0 * float(r["mu_rate"]) for r in srs],
                    **figures,
                    "stall_ratio": [v for v in map(run_stall_ratio, srs) if v is not None],
                    "stall_counts": [c for c in map(stall_counts, srs) if c is not None],
                    "lockins": [float(r["lockins"]) for r in srs if r.get("lockins") is not None],
                    "seed_key": [cfg.get("seed", 0), stage_coordinate(st["name"], cell["id"]), label],
                }
                sample["stall_ratio_run"] = sample["stall_ratio"]
                rows.append({**cell["cell"], "stage": st["name"], "world": st["world"], "system": label,
                             "n": s["n"], "completed_pct": s["completed_pct"], "T": s["T"],
                             "stalls": s["stalls"], "F": s["F"], "mu_pct": s["mu_pct"],
                             **{k: _mean(v) for k, v in figures.items()},
                             "stall_ratio": s["stall_ratio"], "stall_ratio_run": s["stall_ratio_run"],
                             "lockins": s["lockins"],
                             **{n: v for n, v in s["statistics"].items() if n not in names}})
                samples.append(sample)
    return rows, samples


def statistic_columns(axes: Sequence[str], rows: Sequence[Mapping[str, Any]],
                      columns: Sequence[str] = csv_columns()) -> list[str]:
    """The columns sweep.csv adds for the arbiters' own ``statistics()`` figures that no
    arbiter declares (the declared ones are ``columns`` already), in order of appearance;
    the intervals (``<column>_ci``) of summary.json's rows are not columns."""
    known = {"stage", "world", "system", *columns, *axes}
    known |= {f"{k}_ci" for k in known}
    return list(dict.fromkeys(k for r in rows for k in r if k not in known))


def records_by_cell(config: Mapping[str, Any],
                    records: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    """Per cell id of the sweep ``config``, its records (those whose ``cell`` it is);
    records of no cell of the configuration are left out."""
    ids = {cell_key(c["cell"]): c["id"] for c in config["cells"]}
    out: dict[str, list[Mapping[str, Any]]] = {c["id"]: [] for c in config["cells"]}
    for r in records:
        cid = ids.get(cell_key(r.get("cell") or {}))
        if cid is not None:
            out[cid].append(r)
    return out


def _by_stage(records: Sequence[Mapping[str, Any]]) -> dict[str, list[Mapping[str, Any]]]:
    out: dict[str, list[Mapping[str, Any]]] = {}
    for r in records:
        out.setdefault(r["stage"], []).append(r)
    return out


def _mean(values: Sequence[float]) -> float | None:
    return float(np.mean(values)) if len(values) else None


def sweep_markdown(axes: Sequence[str], rows: Sequence[Mapping[str, Any]], columns: Sequence[str] = csv_columns(),
                   headings: Mapping[str, str] | None = None) -> str:
    """The rows of sweep.csv as a Markdown table (rounded), its ``columns`` (with the declared
    figures'; the statistics' own are added) under ``headings`` over the default ones."""
    extra = statistic_columns(axes, rows, columns)
    return table_markdown(axes, rows, (*columns, *extra), headings={**SWEEP_HEADINGS, **(headings or {})},
                          digits={**SWEEP_DIGITS, **figure_digits(columns), **dict.fromkeys(extra, 3)})


def figure_digits(columns: Sequence[str]) -> dict[str, int]:
    """One decimal for each declared figure's column (``<name>_pct``) among ``columns``."""
    return {c: 1 for c in columns if c not in SWEEP_DIGITS and c.endswith(FIGURE_SUFFIX)}


def figure_headings(figures: Sequence[RunFigure]) -> dict[str, str]:
    """The headings of the figures' columns: the declared heading and ``(%)``."""
    return {f"{f.name}{FIGURE_SUFFIX}": f"{f.heading} (%)" for f in figures}


def build_sweep_report(out: Path, meta: Mapping[str, Any], records: Sequence[Mapping[str, Any]], *,
                       plots: bool | None = None, run_wall_time: float | None = None,
                       runs_this_session: int | None = None) -> dict[str, Any]:
    """Write sweep.csv, summary.json, report.md and (unless disabled) the sweep plots."""
    config = meta["config"]
    rep = config.get("report") or {}
    axes = [a["name"] for a in config["sweep"]]
    by_cell = records_by_cell(config, records)
    records = [r for rs in by_cell.values() for r in rs]
    rows, samples = sweep_rows(meta, records)
    _, every = sweep_run_figures(config)
    columns = csv_columns(figure_columns(every))
    extra = statistic_columns(axes, rows, columns)
    headings = figure_headings(every)
    write_text(out / "sweep.csv", table_csv(axes, rows, (*columns, *extra)))
    want_plots = plots if plots is not None else rep.get("plots", True)
    images: list[str] = []
    if want_plots and rows:
        from arbiter_core.views.sweep_plots import sweep_plots
        images = sweep_plots(out, config["sweep"], rows, samples, columns[4:], confidence=rep.get("confidence", CONFIDENCE),
                             n_boot=rep.get("bootstrap", N_BOOT), plot_axes=rep.get("sweep_plot_axes"),
                             labels=headings)
    planned = sum(_planned_runs(c["config"]) for c in config["cells"])
    summary: dict[str, Any] = {
        "experiment": meta.get("name") or out.name, "fingerprint": meta.get("fingerprint"),
        "provenance": meta.get("provenance"), "n_runs": len(records), "planned_runs": planned, "sweep": config["sweep"],
        "cells": [{"id": c["id"], "cell": c["cell"],
                   "n_runs": len(by_cell[c["id"]])}
                  for c in config["cells"]],
        "sweep_phi": rep.get("sweep_phi", "cell"), "rows": _with_intervals(rows, samples, rep, columns[4:]),
        "plots": images, "columns": list(columns), "headings": headings, "statistic_columns": extra,
    }
    if run_wall_time is not None:
        summary["wall_time_s"] = round(run_wall_time, 2)
        summary["runs_this_session"] = runs_this_session
    references = {tuple(format_value(c["cell"][a]) for a in axes): c["config"].get("reference")
                  for c in config["cells"]}
    summary["reference_ranks"] = reference_ranks(axes, rows, references)
    if summary["reference_ranks"]:
        write_text(out / "sweep_ranks.csv", table_csv(axes, summary["reference_ranks"], RANK_COLUMNS))
    tested = rep.get("sweep_plot_axes") or axes
    summary["tested_axes"] = list(tested)
    summary["axis_effects"] = axis_effects(axes, tested, rows, samples, (*EFFECT_METRICS, *figure_columns(every)))
    if summary["axis_effects"]:
        write_text(out / "sweep_effects.csv", table_csv([a for a in axes if a not in tested],
                                                    summary["axis_effects"], EFFECT_COLUMNS))
    if rep.get("sweep_region"):
        summary["sweep_region"] = rep["sweep_region"]
        summary["region_contrast"] = region_contrast(axes, rep["sweep_region"], rows, samples,
                                                     (*REGION_METRICS, *figure_columns(every)))
        write_text(out / "sweep_region.csv", table_csv([a for a in axes if a not in rep["sweep_region"]],
                                                   summary["region_contrast"], REGION_COLUMNS))
    targets = rep.get("targets")
    if targets:
        summary["targets"] = targets
        summary["target_distances"] = target_distances(axes, rows, targets, samples)
        write_text(out / "sweep_targets.csv", table_csv(axes, summary["target_distances"], target_columns(targets)))
    write_text(out / "summary.json", json.dumps(summary, indent=2, default=json_default) + "\n")
    write_text(out / "report.md", sweep_report_markdown(summary, axes, rows, images))
    return summary


def _with_intervals(rows: Sequence[Mapping[str, Any]], samples: Sequence[Mapping[str, Any]],
                    rep: Mapping[str, Any], metrics: Sequence[str] = SWEEP_METRICS) -> list[dict[str, Any]]:
    """The rows with ``<metric>_ci`` (``[low, high]`` or None) for each metric of
    sweep.csv: the plots' bands (:func:`arbiter_core.views.sweep_plots.band`), for summary.json."""
    from arbiter_core.views.sweep_plots import band
    conf, n_boot = rep.get("confidence", CONFIDENCE), rep.get("bootstrap", N_BOOT)
    out = []
    for row, sample in zip(rows, samples):
        cis = {f"{m}_ci": (None if row[m] is None else band(m, sample, confidence=conf, n_boot=n_boot))
               for m in metrics}
        out.append({**row, **{k: None if v is None else list(v) for k, v in cis.items()}})
    return out


def _targets_section(axes: Sequence[str], t: Mapping[str, Any], distances: Sequence[Mapping[str, Any]]) -> list[str]:
    """report.md's "Closest to the targets": what is scored, then the 10 closest cells."""
    scale = ("|target|" if t.get("scale", "relative") == "relative"
             else "the metric spread over the cells (floored at one cell mean standard error)")
    per_stage = t.get("stages") or {t.get("stage") or "": {"values": t["values"], "require": t.get("require") or {}}}
    parts = []
    for stage, st in per_stage.items():
        goal = ", ".join(f"{k} = {v:g}" for k, v in st["values"].items())
        need = ", ".join(f"{m} in [{lo:g}, {hi:g}]" for m, (lo, hi) in st["require"].items())
        parts.append(f"{'in stage ' + stage + ': ' if stage else ''}targets {goal}{'; feasible: ' + need if need else ''}")
    lines = ["", "## Closest to the targets", "",
             f"System {t['system']}, " + "; ".join(parts) + f"; distance = sum of |value - target| / {scale}"
             + (", added over the stages" if t.get("stages") else "")
             + ". The 10 closest cells (all: [sweep_targets.csv](sweep_targets.csv)):", ""]
    lines.append(table_markdown(axes, distances[:10], target_columns(t)))
    if t.get("stages") or t.get("require"):
        lines += _failures_section(axes, t, distances)
    return lines


def _failures_section(axes: Sequence[str], t: Mapping[str, Any], distances: Sequence[Mapping[str, Any]]) -> list[str]:
    """report.md's "Which requirements fail": per requirement the cells failing it and the
    value closest to its bounds, then the failures per value of each axis."""
    feasible = sum(1 for r in distances if r.get("feasible"))
    rows = [{**r, "bounds": f"[{r['low']:g}, {r['high']:g}]",
             "closest": None if r["closest"] is None else float(f"{r['closest']:.3g}")}
            for r in requirement_failures(distances, t)]
    lines = ["", "### Which requirements fail", "",
             f"{feasible} of {len(distances)} cells meet every requirement. Per requirement, the cells that "
             "fail it and the value of the cell that came closest to its bounds:", "",
             table_markdown(["requirement"], rows, ["bounds", "failing", "cells", "closest"]),
             "The cells failing each requirement, per value of each axis:", "",
             table_markdown(["axis", "value"], failures_by_axis(axes, distances, t),
                            ["cells", "feasible", *(r["requirement"] for r in rows)])]
    return lines


def _section(title: str, intro: str, csv_name: str, group: Sequence[str], rows: Sequence[Mapping[str, Any]],
             columns: Sequence[str]) -> list[str]:
    """A report.md section: a heading, one line saying what the rows are, their table (when
    not too long) and a link to the CSV that holds them all."""
    lines = ["", f"## {title}", "", f"{intro} (all: [{csv_name}]({csv_name})):", ""]
    if len(rows) <= MAX_TABLE_ROWS:
        lines.append(table_markdown(group, rows, columns))
    return lines


def _planned_runs(cfg: Mapping[str, Any]) -> int:
    return sum(len(st["systems"]) * sum(st["runs"].values()) for st in cfg["stages"])


def sweep_report_markdown(summary: Mapping[str, Any], axes: Sequence[str], rows: Sequence[Mapping[str, Any]],
                          images: Sequence[str]) -> str:
    """report.md of a sweep: what was swept, the table (or a pointer to the CSV), the plots."""
    spec = summary["sweep"]
    lines = [f"# {summary['experiment']}: a sweep of {len(summary['cells'])} cells", ""]
    lines += [f"- {line}" for line in provenance_lines(summary.get("provenance"))]
    for a in spec:
        lines.append(f"- axis `{a['name']}`: `{a['path']}` in {', '.join(format_value(v) for v in a['values'])}")
    lines += ["", f"{summary['n_runs']} of {summary['planned_runs']} planned runs recorded "
              f"(a stage choosing its best system counts it once)."]
    if summary.get("wall_time_s") is not None:
        lines.append(f"Last `arbiter run`: {summary.get('runs_this_session')} runs in {summary['wall_time_s']} s "
                     f"wall time.")
    scoring = ("phi, and so F, pooled over every cell's runs of the stage (`report.sweep_phi: stage`, "
               "Eqs. 16-17), so F compares across cells" if summary.get("sweep_phi") == "stage" else
               "each cell's stages are scored on their own: phi, and so F, from the runs of that cell's "
               "stage (Eqs. 16-17)")
    lines += ["", f"Scoring: {scoring}. Per-cell Tables 5 and 6 are not drawn here; every run is in "
              "`runs.jsonl` with its `cell`.", "", "## Results", "", "All rows: [sweep.csv](sweep.csv).", ""]
    if len(rows) <= MAX_TABLE_ROWS:
        lines.append(sweep_markdown(axes, rows, summary.get("columns") or csv_columns(), summary.get("headings")))
    else:
        lines.append(f"({len(rows)} rows: too many to show here.)")
    if summary.get("axis_effects"):
        lines += _section("Does an axis matter?",
                          "Kruskal-Wallis tests of the per-run values across each axis's values, the other tested "
                          "axes pooled, per value of the remaining axes", "sweep_effects.csv",
                          [a for a in axes if a not in summary["tested_axes"]], summary["axis_effects"],
                          EFFECT_COLUMNS)
    if summary.get("region_contrast"):
        lines += _section(f"The region {region_text(summary['sweep_region'])} against the rest",
                          "Means of the per-run values of the cells inside the region and outside it",
                          "sweep_region.csv", [a for a in axes if a not in summary["sweep_region"]],
                          summary["region_contrast"], REGION_COLUMNS)
    ranks = summary.get("reference_ranks") or []
    if ranks:
        first = sum(1 for r in ranks if r["rank"] == 1)
        lines += ["", "## Rank of the reference system", "",
                  f"By mean F among the systems of its stage, in each cell (1 = best): first in {first} of "
                  f"{len(ranks)} (cell, stage) pairs. All rows: [sweep_ranks.csv](sweep_ranks.csv).", ""]
        if len(ranks) <= MAX_TABLE_ROWS:
            lines.append(table_markdown(axes, ranks, RANK_COLUMNS))
    if summary.get("target_distances"):
        lines += _targets_section(axes, summary["targets"], summary["target_distances"])
    if images:
        lines += ["## Plots", ""]
        lines += [f"![{Path(i).stem}]({i})" for i in images]
    return "\n".join(lines) + "\n"
