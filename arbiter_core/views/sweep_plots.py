"""The sweep plots, ``plots/sweep_<metric>.png``, one per metric of sweep.csv.

* one axis: the metric against the axis values, a line per system and a panel per
  stage, with a band at the file's ``report.confidence`` (default 95 %): a Wilson
  interval for the completed share, a bootstrap interval of the mean with
  ``report.bootstrap`` resamples for every other metric, seeded from the cell's seed
  and the row (:func:`arbiter_core.results.intervals.mean_interval`);
* two axes or more: heat maps with the first axis down and the second across,
  a panel per stage and system (and per value of each further axis), one colour
  scale for the whole figure, every cell annotated with its value.

``report: {sweep_plot_axes: [b, k1]}`` chooses the axes drawn first (the heat maps'
rows and columns); with one name, lines against that axis, a line per system and
value of the other axes.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.experiments.metrics import CONFIDENCE, N_BOOT
from arbiter_core.results.intervals import ci_seed, mean_interval, wilson_ci
from arbiter_core.results.stall_effect import pooled_ci
from arbiter_core.views.plotting import colors_for, figure, safe_name
from arbiter_core.experiments.sweep import format_value
from arbiter_core.views.textfit import wrap_to

METRIC_LABELS = {
    "completed_pct": "completed (%)", "T": "T (s)", "stalls": "σ (stalls)", "F": "F = (T + φσ)/2",
    "mu_pct": "μ: chosen ≠ alpha (%)",
    "stall_ratio": "μ stall / μ free (pooled)", "stall_ratio_run": "μ stall / μ free (mean per run)",
    "lockins": "lock-ins (per row)",
}


def band(metric: str, sample: Mapping[str, Any], *, confidence: float = CONFIDENCE,
         n_boot: int = N_BOOT) -> tuple[float, float] | None:
    """The ``confidence`` interval of one row's ``metric`` from its per-run ``sample``
    (:func:`~arbiter_core.views.sweep_report.sweep_rows`); the bootstrap's seed is
    ``ci_seed(*sample["seed_key"], metric)`` (:func:`~arbiter_core.results.intervals.mean_interval`),
    so each row and metric has its own."""
    if metric == "completed_pct":
        k, n = sample["completed"]
        ci = wilson_ci(k, n, confidence=confidence)
        return None if ci is None else (100.0 * ci[0], 100.0 * ci[1])
    if metric == "stall_ratio":
        ci = pooled_ci(np.array(sample["stall_counts"], float).reshape(-1, 4), confidence=confidence,
                       n_boot=n_boot, seed=ci_seed(*sample["seed_key"], metric))
        return None if ci is None else (ci[0], ci[1])
    if metric == "lockins":
        return None
    return mean_interval(sample[metric], *sample["seed_key"], metric, confidence=confidence, n_boot=n_boot)


def sweep_figures(axes: Sequence[Mapping[str, Any]], rows: Sequence[Mapping[str, Any]],
                  samples: Sequence[Mapping[str, Any]], metrics: Sequence[str] = tuple(METRIC_LABELS), *,
                  confidence: float = CONFIDENCE, n_boot: int = N_BOOT,
                  plot_axes: Sequence[str] | None = None, labels: Mapping[str, str] | None = None) -> dict[str, Any]:
    """A figure per metric of ``metrics`` (default: all) that applies to some row, by
    its file name (``plots/sweep_<metric>.png``); ``confidence`` and ``n_boot`` set
    the bands of the lines; ``plot_axes`` names the axes drawn first (one: lines);
    ``labels`` override metrics' labels."""
    chosen = list(plot_axes or ())
    lines_only = len(chosen) == 1
    axes = sorted(axes, key=lambda a: chosen.index(a["name"]) if a["name"] in chosen else len(chosen))
    systems = list(dict.fromkeys(r["system"] for r in rows))
    figures = {}
    for metric in metrics:
        label = (labels or {}).get(metric) or METRIC_LABELS.get(metric, metric)
        if all(r[metric] is None for r in rows):
            continue
        if len(axes) == 1 or lines_only:
            fig = _lines(axes, rows, samples, metric, label, colors_for(systems), confidence, n_boot)
        else:
            fig = _heatmaps(axes, rows, metric, label)
        figures[f"plots/sweep_{safe_name(metric)}.png"] = fig
    return figures


def sweep_plots(out: Path, axes: Sequence[Mapping[str, Any]], rows: Sequence[Mapping[str, Any]],
                samples: Sequence[Mapping[str, Any]], metrics: Sequence[str] = tuple(METRIC_LABELS), *,
                confidence: float = CONFIDENCE, n_boot: int = N_BOOT,
                plot_axes: Sequence[str] | None = None, labels: Mapping[str, str] | None = None) -> list[str]:
    """Write :func:`sweep_figures` under ``out``; return their paths relative to ``out``."""
    (out / "plots").mkdir(exist_ok=True)
    figures = sweep_figures(axes, rows, samples, metrics, confidence=confidence, n_boot=n_boot,
                            plot_axes=plot_axes, labels=labels)
    for name, fig in figures.items():
        fig.savefig(out / name)
    return list(figures)


def _positions(values: Sequence[Any]) -> tuple[list[float], bool]:
    """x positions of an axis's values: the values when all are real numbers, else 0, 1, ..."""
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values)
    return ([float(v) for v in values] if numeric else [float(i) for i in range(len(values))]), numeric


def _lines(axes: Sequence[Mapping[str, Any]], rows: Sequence[Mapping[str, Any]], samples: Sequence[Mapping[str, Any]],
           metric: str, label: str, colors: Mapping[str, Any], confidence: float, n_boot: int) -> Any:
    """The metric against ``axes[0]``: a line per system and value of the further axes."""
    axis, further = axes[0], list(axes[1:])
    values = list(axis["values"])
    xs, _ = _positions(values)
    index = {format_value(v): i for i, v in enumerate(values)}
    stages = list(dict.fromkeys((r["stage"], r["world"]) for r in rows))
    fig = figure(max(4.5, 4.2 * len(stages)), 4.0)
    fig.set_layout_engine("constrained")
    for k, (stage, world) in enumerate(stages, 1):
        ax = fig.add_subplot(1, len(stages), k)
        series = dict.fromkeys((r["system"], *(format_value(r[a["name"]]) for a in further))
                               for r in rows if r["stage"] == stage)
        style_of = {k: ["-", "--", ":", "-."][n % 4] for n, k in enumerate(dict.fromkeys(k[1:] for k in series))}
        one_system = len({k[0] for k in series}) == 1
        for key in series:
            system = key[0]
            y = np.full(len(values), np.nan)
            lo, hi = np.full(len(values), np.nan), np.full(len(values), np.nan)
            for r, s in zip(rows, samples):
                if (r["stage"] != stage or (r["system"], *(format_value(r[a["name"]]) for a in further)) != key
                        or r[metric] is None):
                    continue
                i = index[format_value(r[axis["name"]])]
                y[i] = r[metric]
                ci = band(metric, s, confidence=confidence, n_boot=n_boot)
                if ci is not None:
                    lo[i], hi[i] = ci
            if np.all(np.isnan(y)):
                continue
            name = ", ".join([system, *(f"{a['name']}={v}" for a, v in zip(further, key[1:]))])
            line, = ax.plot(xs, y, marker="o", ms=3, lw=1.2, ls=style_of[key[1:]],
                            color=None if one_system and further else colors[system], label=name)
            ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.18, lw=0)
        ax.set_xticks(xs, [format_value(v) for v in values], fontsize=8)
        panel = fig.get_figwidth() / len(stages) - 0.7
        ax.set_xlabel(wrap_to(f"{axis['name']} ({axis['path']})", panel, 8), fontsize=8)
        ax.set_ylabel(wrap_to(label, 2.6, 8), fontsize=8)
        ax.set_title(wrap_to(f"{stage} in {world}", panel, 9), fontsize=9)
        if ax.lines:
            ax.legend(fontsize=7)
    fig.suptitle(wrap_to(f"{label}: mean per cell, {100 * confidence:g} % band", fig.get_figwidth() - 0.2, 10),
                 fontsize=10)
    return fig


def _heatmaps(axes: Sequence[Mapping[str, Any]], rows: Sequence[Mapping[str, Any]], metric: str, label: str) -> Any:
    a0, a1, further = axes[0], axes[1], list(axes[2:])
    i0 = {format_value(v): i for i, v in enumerate(a0["values"])}
    i1 = {format_value(v): i for i, v in enumerate(a1["values"])}
    panels: dict[tuple, np.ndarray] = {}
    for r in rows:
        if r[metric] is None:
            continue
        key = (r["stage"], r["world"], r["system"], *(format_value(r[a["name"]]) for a in further))
        grid = panels.setdefault(key, np.full((len(i0), len(i1)), np.nan))
        grid[i0[format_value(r[a0["name"]])], i1[format_value(r[a1["name"]])]] = r[metric]
    order = {k: n for n, k in enumerate(itertools.product(*([format_value(v) for v in a["values"]]
                                                              for a in further)))}
    first_seen = {k: n for n, k in enumerate(panels)}
    keys = sorted(panels, key=lambda k: (order[tuple(k[3:])], first_seen[k]))
    last = len(further[-1]["values"]) if further else 0
    cols = last if 1 < last <= 4 and len(keys) % last == 0 else min(len(keys), 4)  # a row per value of the others
    nrows = -(-len(keys) // cols)
    cell_w = 0.55 * len(i1) + 1.6
    cell_h = 0.4 * len(i0) + 1.4
    fig = figure(max(4.0, cols * cell_w + 1.2), nrows * cell_h + 0.6)
    fig.set_layout_engine("constrained")
    finite = np.concatenate([g[np.isfinite(g)] for g in panels.values()])
    vmin, vmax = float(finite.min()), float(finite.max())
    im = None
    for n, key in enumerate(keys, 1):
        ax = fig.add_subplot(nrows, cols, n)
        grid = panels[key]
        im = ax.imshow(grid, cmap="viridis", vmin=vmin, vmax=vmax if vmax > vmin else vmin + 1, aspect="auto")
        for (y, x), v in np.ndenumerate(grid):
            if np.isfinite(v):
                ax.text(x, y, f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}", ha="center", va="center", fontsize=6,
                        color="white" if v < (vmin + vmax) / 2 else "black")
        ax.set_xticks(range(len(i1)), list(i1), fontsize=7)
        ax.set_yticks(range(len(i0)), list(i0), fontsize=7)
        ax.set_xlabel(a1["name"], fontsize=8)
        ax.set_ylabel(a0["name"], fontsize=8)
        extra = ", ".join(f"{a['name']}={v}" for a, v in zip(further, key[3:]))
        ax.set_title(wrap_to(f"{key[2]} in {key[1]} ({key[0]}){', ' + extra if extra else ''}",
                             fig.get_figwidth() / cols - 0.5, 8), fontsize=8)
    fig.suptitle(wrap_to(f"{label}: mean per cell ({a0['name']} = {a0['path']}, {a1['name']} = {a1['path']})",
                         fig.get_figwidth() - 0.2, 9), fontsize=9)
    if im is not None:
        fig.colorbar(im, ax=fig.axes, fraction=0.03, pad=0.02)
    return fig
