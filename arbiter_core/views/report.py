"""An experiment's report, rebuilt from its output directory alone.

:func:`build_report` reads ``experiment.json``, ``runs.jsonl`` and the per-run
traces (``traces/*.npz``) and writes:

* ``summary.json``: per stage phi, mean F, the bad-run threshold, per-system
  metrics and per-run F, good and bad; Tables 5 and 6 as rows; the t-test variant;
* ``table5.md``/``table5.csv`` and ``table6.md``/``table6.csv``, and ``report.md``
  with both tables and the plots;
* ``plots/``: ``world_<stage>.png`` (the world with a few trajectories per
  system, a grid of panels), ``F_boxplot.png`` (F per system, one panel per stage),
  ``antibody_usage.png`` (share of iterations each antibody ran, per system and
  stage) and ``concentrations.png`` (one idiotypic run's concentrations as an
  antibody x time heat map, over its selections).
"""
from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.experiments.metrics import CONFIDENCE, N_BOOT
from arbiter_core.experiments.provenance import provenance_lines
from arbiter_core.results.declared import declared_figures
from arbiter_core.results.completeness import completeness, is_partial, partial_lines
from arbiter_core.results.files import json_default, write_text
from arbiter_core.results.reader import load_output, load_trace
from arbiter_core.results.stats import analyse
from arbiter_core.results.tables import (csv_text, fmt, interval_columns, statistic_names, table5_csv_keys,
                                         table5_markdown, table6_csv_keys, table6_csv_rows, table6_markdown)
from arbiter_core.views.plotting import colors_for, draw_world, figure, safe_name
from arbiter_core.views.scene import normalized_concentrations
from arbiter_core.views.textfit import wrap_to

_TRAJ_COLORS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown")


def build_report(out_dir: str | os.PathLike, *, registry: Any | None = None, plots: bool | None = None,
                 run_wall_time: float | None = None, runs_this_session: int | None = None) -> dict[str, Any]:
    """Recompute every table, summary and plot of ``out_dir``; return the summary."""
    out = Path(out_dir)
    meta, records = load_output(out)
    config = meta.get("config") or {}
    if "replications" in config:
        from arbiter_core.views.replication_report import build_replication_report  # builds on the results layer
        return build_replication_report(out, meta, records, run_wall_time=run_wall_time,
                                        runs_this_session=runs_this_session)
    if "sweep" in config:
        from arbiter_core.views.sweep_report import build_sweep_report  # the sweep layer builds on this module
        return build_sweep_report(out, meta, records, plots=plots, run_wall_time=run_wall_time,
                                  runs_this_session=runs_this_session)
    stage_list = [(s["name"], s["world"]) for s in config.get("stages", [])] or None
    if stage_list is not None:
        known = {s for s, _ in stage_list}
        records = [r for r in records if r.get("stage") in known]
    order = list((config.get("systems") or {}).keys()) or None
    rep_cfg = config.get("report") or {}
    summary = analyse(records, stages=stage_list, reference=config.get("reference"), order=order,
                      seed=int(config.get("seed") or 0), confidence=rep_cfg.get("confidence", CONFIDENCE),
                      n_boot=rep_cfg.get("bootstrap", N_BOOT), baselines=meta.get("baselines", ()),
                      figures=declared_figures(meta, config))
    summary = {"experiment": meta.get("name") or out.name, "fingerprint": meta.get("fingerprint"),
               "provenance": meta.get("provenance"), "n_runs": len(records), **summary}
    if run_wall_time is not None:
        summary["wall_time_s"] = round(run_wall_time, 2)
        summary["runs_this_session"] = runs_this_session
    for st in summary["stages"]:
        st["systems_run"] = list(st["systems"])
    summary["runs_planned"] = completeness(config, records)
    summary["partial"] = is_partial(summary["runs_planned"])
    planned = {(r["stage"], r["system"]): r["planned"] for r in summary["runs_planned"]}
    for row in summary["table5"]:
        row["planned"] = planned.get((row["stage"], row["system"]))

    t5_md, t6_md = table5_markdown(summary["table5"], summary["figure_headings"]), table6_markdown(summary["table6"])
    write_text(out / "table5.md", t5_md)
    write_text(out / "table6.md", t6_md)
    write_text(out / "table5.csv", csv_text(interval_columns(summary["table5"]),
                                            table5_csv_keys() + statistic_names(summary["table5"])))
    write_text(out / "table6.csv", csv_text(table6_csv_rows(summary["table6"]), table6_csv_keys()))

    want_plots = plots if plots is not None else (config.get("report") or {}).get("plots", True)
    images: list[str] = []
    if want_plots and records:
        images = make_plots(out, meta, records, summary, registry=registry)
    summary["plots"] = images
    write_text(out / "summary.json", json.dumps(summary, indent=2, default=json_default) + "\n")
    write_text(out / "report.md", report_markdown(summary, t5_md, t6_md, images))
    return summary


def report_markdown(summary: Mapping[str, Any], t5: str, t6: str, images: Sequence[str]) -> str:
    lines = [f"# {summary['experiment']}", ""]
    lines += [f"- {line}" for line in provenance_lines(summary.get("provenance"))]
    lines += [""] if summary.get("provenance") else []
    lines += partial_lines(summary.get("runs_planned") or [])
    lines.append(f"{summary['n_runs']} runs. Reference system for Table 6: {summary['reference']}.")
    if summary.get("wall_time_s") is not None:
        lines.append(f"Last `arbiter run`: {summary.get('runs_this_session')} runs in {summary['wall_time_s']} s wall time.")
    lines.append("")
    for st in summary["stages"]:
        lines.append(f"- stage {st['stage']} in {st['world']}: {st['n_runs']} runs, phi = {fmt(st['phi'], 3)}, "
                     f"mean F = {fmt(st['mean_F'], 1)}, bad runs: F >= {fmt(st['bad_threshold_F'], 1)}")
    ivs = summary["intervals"]
    lines += ["", "## Table 5: means of T, σ, F and μ, with % of good and bad runs", "",
              f"Each cell: mean [low, high], a {100 * ivs['confidence']:g} % interval: {ivs['means']} of the "
              f"mean ({ivs['n_boot']} resamples, seeded) for T, σ, F and μ; {ivs['shares']} for the shares "
              f"of good, bad and completed runs.", "", t5,
              "## Table 6: significance levels against the reference", "",
              f"Test: {summary['ttest']}. Holm columns: {summary['multiple_tests']}.", "", t6]
    if images:
        lines += ["## Plots", ""]
        lines += [f"![{Path(p).stem}]({p})" for p in images]
    return "\n".join(lines) + "\n"


# -- plots --------------------------------------------------------------------------------

def _world_map(world: str, options: Mapping[str, Any], registry: Any) -> Any:
    try:
        from arbiter_core.registry import get_registry
        reg = registry or get_registry()
        return reg.open_world(world, **dict(options)).world_map()
    except Exception:  # noqa: BLE001 - a report draws what it can
        return None


def make_plots(out: Path, meta: Mapping[str, Any], records: Sequence[Mapping[str, Any]],
               summary: Mapping[str, Any], *, registry: Any | None = None) -> list[str]:
    """Write the report's PNGs under ``out/plots``; return their paths relative to ``out``."""
    plot_dir = out / "plots"
    plot_dir.mkdir(exist_ok=True)
    config = meta.get("config") or {}
    n_traj = int((config.get("report") or {}).get("trajectories", 3))
    stage_cfg = {s["name"]: s for s in config.get("stages", [])}
    order = list((config.get("systems") or {}).keys())
    labels = list(dict.fromkeys(order + [r["system"] for r in records]))
    colors = colors_for(labels)
    antibodies = list(meta.get("antibodies") or [])
    stages = summary["stages"]
    images: list[str] = []

    def save(fig: Any, name: str) -> None:
        fig.savefig(out / name)
        images.append(name)

    # 1. each stage's world with a few trajectories per system: one panel per system
    if n_traj > 0:
        for st in stages:
            wm = _world_map(st["world"], (stage_cfg.get(st["stage"]) or {}).get("world_options") or {}, registry)
            paths = {label: _stage_paths(out, records, st["stage"], label, n_traj) for label in st["systems"]}
            save(trajectory_figure(st, wm, paths, n_traj), f"plots/world_{safe_name(st['stage'])}.png")

    # 2. box plots of F per system, one panel per stage
    if stages:
        save(f_boxplot_figure(stages, colors), "plots/F_boxplot.png")

    # 3. antibody usage per system (share of iterations), one heat map per stage
    usage_stages = [st for st in stages if all(s.get("antibody_usage") for s in st["systems"].values())]
    if usage_stages:
        save(_usage_figure(usage_stages, antibodies), "plots/antibody_usage.png")

    # 4. concentrations of one idiotypic run (the first finished one of the earliest stage)
    stage_idx = {st["stage"]: i for i, st in enumerate(stages)}
    uses = meta.get("uses_concentrations") or {}
    conc_runs = sorted((r for r in records if uses.get(r["system"])),
                       key=lambda r: (stage_idx.get(r["stage"], len(stage_idx)), not r.get("completed"),
                                      str(r.get("paratope")), int(r.get("replicate", 0)), r["run_id"]))
    for r in conc_runs:
        tr = load_trace(out, r)
        if tr is None or "concentrations" not in tr or not len(tr["time"]):
            continue
        title = f"run {r['run_id']} ({r['system']}, {r['world']}, T = {r['T']:.1f} s)"
        save(concentration_figure(tr, antibodies, title), "plots/concentrations.png")
        break
    return images


def _antibody_labels(antibodies: Sequence[str], n: int) -> list[str]:
    """Tick labels ``"j name"`` for antibodies 0..n-1 (just ``"j"`` without names)."""
    if len(antibodies) != n:
        return [str(j) for j in range(n)]
    return [a if a == str(j) else f"{j} {a}" for j, a in enumerate(antibodies)]


def _stage_paths(out: Path, records: Sequence[Mapping[str, Any]], stage: str, system: str,
                 n: int) -> list[tuple[str, np.ndarray, bool]]:
    """``(run label, K x 2 path, completed)`` of the first ``n`` traced runs of a system."""
    rs = sorted((r for r in records if r["stage"] == stage and r["system"] == system),
                key=lambda r: (int(r.get("replicate", 0)), str(r.get("paratope")), r["run_id"]))
    paths = []
    for r in rs[:n]:
        tr = load_trace(out, r)
        if tr is not None and len(tr["x"]):
            paths.append((f"{r['paratope']}#{r.get('replicate', 0)}",
                          np.column_stack([tr["x"], tr["y"]]), bool(r.get("completed"))))
    return paths


def trajectory_grid(n: int, aspect: float) -> tuple[int, int]:
    """(rows, cols) for ``n`` world panels of height/width ``aspect``: the grid whose
    whole is nearest 4:5 (height:width), so that panels stay large."""
    cols = max(1, min(n, round(math.sqrt(n * aspect / 0.8))))
    return -(-n // cols), cols


def trajectory_figure(stage: Mapping[str, Any], world_map: Any,
                      paths: Mapping[str, Sequence[tuple[str, np.ndarray, bool]]], n_traj: int) -> Any:
    """One panel per system, in a grid: the world and the paths of a few runs, each
    ending in a dot (finished) or a cross (time limit reached); one legend for all."""
    from matplotlib.lines import Line2D
    labs = list(stage["systems"])
    aspect = 0.75
    if world_map is not None:
        xmin, ymin, xmax, ymax = world_map.bounds
        aspect = max(0.2, min(3.0, (ymax - ymin) / max(xmax - xmin, 1e-9)))
    rows, cols = trajectory_grid(len(labs), aspect)
    panel_w = 7.0 if cols == 1 else 4.6
    fig = figure(panel_w * cols, rows * (panel_w * aspect + 0.45) + 1.0)
    fig.set_layout_engine("constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    run_colors: dict[str, Any] = {}
    for k, ax in enumerate(axes.flat):
        if k >= len(labs):
            ax.set_axis_off()
            continue
        label = labs[k]
        if world_map is not None:
            draw_world(ax, world_map)
        else:
            ax.set_aspect("equal", adjustable="datalim")
        for run, xy, completed in paths.get(label, ()):
            c = run_colors.setdefault(run, _TRAJ_COLORS[len(run_colors) % len(_TRAJ_COLORS)])
            ax.plot(xy[:, 0], xy[:, 1], lw=0.7, alpha=0.85, color=c)
            ax.plot(xy[-1, 0], xy[-1, 1], ls="none", marker="o" if completed else "X", ms=6,
                    mfc=c, mec="white", mew=0.8, zorder=7)
        ax.set_title(f"{label}: F = {stage['systems'][label]['F']:.0f}", fontsize=9)
        ax.tick_params(labelsize=7)
        ax.set_xlabel("x (m)" if k + cols >= len(labs) else "", fontsize=7)
        ax.set_ylabel("y (m)" if k % cols == 0 else "", fontsize=7)
    handles = [Line2D([], [], color=c, lw=1.5, label=f"run {run}") for run, c in run_colors.items()]
    handles += [Line2D([], [], ls="none", marker="o", color="0.3", label="end: finished"),
                Line2D([], [], ls="none", marker="X", color="0.3", label="end: time limit")]
    spare = list(axes.flat[len(labs):])
    if spare:
        spare[0].legend(handles=handles, loc="center", fontsize=9, frameon=False)
    else:
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle(f"{stage['world']} (stage {stage['stage']}): the first {n_traj} runs of each system",
                 fontsize=11)
    return fig


def f_boxplot_figure(stages: Sequence[Mapping[str, Any]], colors: Mapping[str, Any]) -> Any:
    """F per system (box plots), one panel per stage, with the stage's mean F (Eq. 17's
    good/bad split: runs below it are good) as a labelled dashed line."""
    from matplotlib.lines import Line2D
    fig = figure(max(4.0, 0.55 * max(len(s["systems"]) for s in stages) * len(stages) + 2), 4.6)
    fig.set_layout_engine("constrained")
    for i, st in enumerate(stages, 1):
        ax = fig.add_subplot(1, len(stages), i)
        labs = list(st["systems"])
        data = [[run["F"] for run in st["runs"] if run["system"] == lab] for lab in labs]
        bp = ax.boxplot(data, patch_artist=True)
        ax.set_xticks(range(1, len(labs) + 1), labs, rotation=45 if len(labs) > 4 else 0, fontsize=8)
        for patch, lab in zip(bp["boxes"], labs):
            patch.set_facecolor(colors[lab])
            patch.set_alpha(0.6)
        ax.axhline(st["mean_F"], color="0.4", lw=0.8, ls="--")
        ax.set_title(wrap_to(f"F in {st['world']} ({st['stage']}); dashed: the stage's mean F = {st['mean_F']:.0f}",
                             fig.get_figwidth() / len(stages) - 0.6, 9), fontsize=9)
        if i == 1:
            ax.set_ylabel("F = (T + φσ)/2  (lower is better)")
            handles = [Line2D([], [], color="0.4", lw=0.8, ls="--"), bp["medians"][0]]
    names = ["the stage's mean F over all its runs (a run below it is good)", "median of the system"]
    wide = fig.get_figwidth() >= 7.5
    fig.legend(handles, names if wide else [wrap_to(n, fig.get_figwidth() - 0.8, 8) for n in names],
               loc="outside lower center", ncol=2 if wide else 1, fontsize=8, frameon=False)
    return fig


def _usage_figure(usage_stages: Sequence[Mapping[str, Any]], antibodies: Sequence[str]) -> Any:
    n_ab = len(next(iter(usage_stages[0]["systems"].values()))["antibody_usage"])
    ab_labels = _antibody_labels(antibodies, n_ab)
    fig = figure(max(6.0, 0.45 * n_ab + 2), 1.2 + sum(0.3 * len(st["systems"]) + 0.8 for st in usage_stages))
    heights = [len(st["systems"]) for st in usage_stages]
    gs = fig.add_gridspec(len(usage_stages), 1, height_ratios=heights)
    for i, st in enumerate(usage_stages):
        ax = fig.add_subplot(gs[i])
        labs = list(st["systems"])
        M = np.array([st["systems"][lab]["antibody_usage"] for lab in labs], float)
        M = M / np.maximum(M.sum(axis=1, keepdims=True), 1)
        im = ax.imshow(100 * M, aspect="auto", cmap="viridis")
        ax.set_yticks(range(len(labs)), labs, fontsize=8)
        ax.set_xticks(range(n_ab), ab_labels, rotation=60, ha="right", fontsize=7)
        ax.set_title(f"antibody usage (% of iterations) in {st['world']} ({st['stage']})", fontsize=9)
        fig.colorbar(im, ax=ax, fraction=0.03, pad=0.01)
    fig.tight_layout()
    return fig


#: Above this many antibodies the antibody axes show numbers only (names would overlap).
MAX_NAMED_ANTIBODIES = 24


def concentration_figure(trace: Mapping[str, np.ndarray], antibodies: Sequence[str], title: str) -> Any:
    """Top: the normalized concentrations (Eq. 13) as a heat map, antibody x time.
    Bottom, on the same axes: alpha, the antibody chosen where it is not alpha, and the
    stalled iterations. Antibody axes have one integer tick per antibody."""
    from matplotlib.ticker import MaxNLocator
    C = normalized_concentrations(trace["concentrations"])
    t = np.asarray(trace["time"], dtype=float)
    n_ab = C.shape[1]
    step = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    edges = np.append(t, t[-1] + step)
    named = n_ab <= MAX_NAMED_ANTIBODIES
    ab_labels = _antibody_labels(antibodies, n_ab) if named else []
    fig = figure(10, 3.2 + 0.36 * min(n_ab, MAX_NAMED_ANTIBODIES))
    fig.set_layout_engine("constrained")
    gs = fig.add_gridspec(2, 2, width_ratios=[60, 1])
    ax = fig.add_subplot(gs[0, 0])
    mesh = ax.pcolormesh(edges, np.arange(n_ab + 1) - 0.5, C.T, cmap="viridis", shading="flat",
                         rasterized=True)
    fig.colorbar(mesh, cax=fig.add_subplot(gs[0, 1]), label="normalized concentration")
    ax.set_title(f"concentrations of {title}", fontsize=9)
    ax2 = fig.add_subplot(gs[1, 0], sharex=ax)
    ax2.set_title("selections: alpha (Eq. 6) and the antibody that ran where the network chose another",
                  fontsize=9)
    ax2.scatter(t, trace["alpha"], s=5, marker="|", color="0.5", label="alpha (best match)")
    differ = trace["chosen"] != trace["alpha"]
    ax2.scatter(t[differ], trace["chosen"][differ], s=7, color="tab:red", label="chosen, where not alpha")
    stalled = np.asarray(trace["stalled"], dtype=bool)
    ax2.scatter(t[stalled], np.full(int(stalled.sum()), -1), s=5, marker="s", color="k", label="stalled")
    ax2.set_ylim(-1.7, n_ab - 0.5)
    ax2.set_xlabel("time (s)")
    ax2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)
    for a, ticks, names in ((ax, list(range(n_ab)), ab_labels), (ax2, [-1, *range(n_ab)], ["stalled", *ab_labels])):
        if named:
            a.set_yticks(ticks, names, fontsize=7)
        else:
            a.yaxis.set_major_locator(MaxNLocator(integer=True))
        a.set_ylabel("antibody")
    ax.tick_params(labelbottom=False)
    ax.set_xlim(edges[0], edges[-1])
    return fig
