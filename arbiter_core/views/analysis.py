"""``arbiter analyze DIR``'s files: ``analysis.json``, ``analysis.md`` and the plots.

:func:`analyze` computes the analysis (:func:`arbiter_core.results.analysis.analysis_of`)
and writes it, with one figure per group of four panels
(``plots/analysis_<world>_<system>[_<cell>].png``: ranks of the alternatives, success,
distance to alpha, concentration against past use) and one reward landscape
(``plots/landscape_<...>.png``: mean tau per dominant antigen and chosen antibody).
"""
from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.results.analysis import MEASURES, SPLITS, analysis_of, group_slug, group_title, markdown
from arbiter_core.results.files import write_text
from arbiter_core.results.lockins import lockins_of, lockins_report
from arbiter_core.views.plotting import figure

#: Output files, relative to the results directory.
JSON_FILE = "analysis.json"
MD_FILE = "analysis.md"
LOCKINS_JSON = "lockins.json"
LOCKINS_MD = "lockins.md"
ANALYSIS_PREFIX = "plots/analysis_"
LANDSCAPE_PREFIX = "plots/landscape_"


def analyze(out_dir: str | os.PathLike, *, plots: bool = True, registry: Any = None,
            lockins_only: bool = False) -> dict[str, Any]:
    """Analyze the traces in ``out_dir``; write analysis.json, analysis.md and (with ``plots``)
    each group's figures; return the analysis (what analysis.json holds). With
    ``lockins_only``, only the lock-ins (:func:`arbiter_core.results.lockins.lockins_of`),
    into lockins.json and lockins.md."""
    out = Path(out_dir)
    if lockins_only:
        found = lockins_of(out, registry=registry)
        write_text(out / LOCKINS_JSON, json.dumps(found, indent=2) + "\n")
        write_text(out / LOCKINS_MD, lockins_report(found))
        return found
    result = analysis_of(out, registry=registry)
    images: list[list[str]] = [[] for _ in result["groups"]]
    if plots:
        (out / "plots").mkdir(exist_ok=True)
        for k, g in enumerate(result["groups"]):
            images[k].append(save(analysis_figure(g), out, f"{ANALYSIS_PREFIX}{group_slug(g)}.png"))
            if "reward_landscape" in g:
                fig = landscape_figure(g, result["antigens"], result["antibodies"])
                images[k].append(save(fig, out, f"{LANDSCAPE_PREFIX}{group_slug(g)}.png"))
    write_text(out / JSON_FILE, json.dumps(result, indent=2) + "\n")
    write_text(out / MD_FILE, markdown(result, images))
    return result


def save(fig: Any, out: Path, name: str) -> str:
    """Save ``fig`` as ``out / name``; return ``name``."""
    fig.savefig(out / name)
    return name


def analysis_figure(g: Mapping[str, Any]) -> Any:
    """Four panels of one group: the rank of alternatives by S1 (stall, free), the success
    of alpha and of alternatives, the distance to alpha of chosen and random others, and
    concentration against iterations since the antibody last ran."""
    fig = figure(12, 3.2, dpi=100)
    ax = fig.subplots(1, 4)
    for k, s in enumerate(SPLITS):
        h = g["rank_histogram"][s]
        ranks = sorted(int(r) for r in h)
        ax[0].bar([r + 0.4 * k - 0.2 for r in ranks], [h[str(r)] for r in ranks], width=0.4, label=s)
    ax[0].set(title="rank of alternatives by S1", xlabel="rank (alpha = 1)", ylabel="iterations")
    ax[0].legend(fontsize=7)
    sr = g["success_rate"]
    xs = np.arange(len(SPLITS))
    for k, kind in enumerate(("alpha", "alternative")):
        ax[1].bar(xs + 0.4 * k - 0.2, [sr[s][kind]["rate"] or 0 for s in SPLITS], width=0.4, label=kind)
    ax[1].set(title="success (tau > 0)", xticks=xs, xticklabels=list(SPLITS), ylim=(0, 1))
    ax[1].legend(fontsize=7)
    sim = [g["similarity"][m] for m in MEASURES]
    xs = np.arange(len(MEASURES))
    ax[2].bar(xs - 0.2, [v["chosen_distance"] if v else 0 for v in sim], width=0.4, label="chosen")
    ax[2].bar(xs + 0.2, [v["baseline_distance"] if v else 0 for v in sim], width=0.4, label="random other")
    ax[2].set(title="distance to alpha", xticks=xs, xticklabels=list(MEASURES))
    ax[2].legend(fontsize=7)
    if g["memory"]:
        b = g["memory"]["bins"]
        ax[3].plot([x["from"] for x in b], [x["mean_concentration"] for x in b], marker="o")
        ax[3].set_xscale("log", base=2)
    ax[3].set(title="concentration vs past use", xlabel="iterations since last run")
    fig.suptitle(group_title(g))
    fig.tight_layout()
    return fig


def landscape_matrix(g: Mapping[str, Any], n: int, l: int) -> tuple[np.ndarray, np.ndarray]:
    """(mean tau, iterations) as L x N arrays; mean tau is NaN where never tried."""
    tau, count = np.full((l, n), np.nan), np.zeros((l, n), dtype=np.int64)
    for c in g["reward_landscape"]["cells"]:
        tau[c["antigen"], c["antibody"]], count[c["antigen"], c["antibody"]] = c["mean_tau"], c["n"]
    return tau, count


def landscape_figure(g: Mapping[str, Any], antigens: Sequence[str], antibodies: Sequence[str]) -> Any:
    """Mean tau per (dominant antigen, chosen antibody) as a heat map, the iterations written
    in each cell and the most common final argmax-P antibody of each antigen outlined."""
    from matplotlib.patches import Rectangle
    l = len(g["learned_policy"]["antigens"])
    n = max([len(antibodies)] + [c["antibody"] + 1 for c in g["reward_landscape"]["cells"]])
    tau, count = landscape_matrix(g, n, l)
    fig = figure(max(6.0, 0.55 * n + 2.5), 0.5 * l + 2.2, dpi=100)
    ax = fig.subplots()
    lim = float(np.nanmax(np.abs(tau))) if np.isfinite(tau).any() else 0.1
    im = ax.imshow(tau, cmap="RdBu", vmin=-lim, vmax=lim, aspect="auto")
    for j in range(l):
        for i in range(n):
            if count[j, i]:
                ax.text(i, j, str(count[j, i]), ha="center", va="center", fontsize=6)
        top = g["learned_policy"]["antigens"][str(j)]["most_common"]
        ax.add_patch(Rectangle((top - 0.5, j - 0.5), 1, 1, fill=False, lw=1.8, ec="black"))
    ax.set_xticks(range(n), [f"{i} {antibodies[i]}" if i < len(antibodies) else str(i) for i in range(n)],
                  rotation=90, fontsize=7)
    ax.set_yticks(range(l), [f"{j} {antigens[j]}" if j < len(antigens) else str(j) for j in range(l)],
                  fontsize=7)
    ax.set(xlabel="chosen antibody", ylabel="dominant antigen")
    fig.colorbar(im, ax=ax, label="mean tau")
    ax.set_title(f"reward landscape: {group_title(g)} (iterations in cells; box: most common final argmax P)",
                 fontsize=8)
    fig.tight_layout()
    return fig
