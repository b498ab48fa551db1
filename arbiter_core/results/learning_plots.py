"""The reward landscape of ``arbiter analyze`` as a heat map, one per group."""
from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

PREFIX = "plots/landscape_"


def landscape_name(g: Mapping[str, Any]) -> str:
    """``plots/landscape_<world>_<system>[_<cell>].png``."""
    name = f"{g['world']}_{g['system']}" + (f"_{g['cell']}" if g.get("cell") else "")
    return PREFIX + re.sub(r"[^A-Za-z0-9_.-]+", "-", name) + ".png"


def landscape_matrix(g: Mapping[str, Any], n: int, l: int) -> tuple[np.ndarray, np.ndarray]:
    """(mean tau, iterations) as L x N arrays; mean tau is NaN where never tried."""
    tau, count = np.full((l, n), np.nan), np.zeros((l, n), dtype=np.int64)
    for c in g["reward_landscape"]["cells"]:
        tau[c["antigen"], c["antibody"]], count[c["antigen"], c["antibody"]] = c["mean_tau"], c["n"]
    return tau, count


def landscape_plots(out: Path, groups: Sequence[Mapping[str, Any]], antigens: Sequence[str],
                    antibodies: Sequence[str]) -> list[str]:
    """Mean tau per (dominant antigen, chosen antibody), the iterations written in each cell and
    the most common final argmax-P antibody of each antigen outlined; returns the file names."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle
    (out / "plots").mkdir(exist_ok=True)
    names = []
    for g in groups:
        if "reward_landscape" not in g:
            continue
        l = len(g["learned_policy"]["antigens"])
        n = max([len(antibodies)] + [c["antibody"] + 1 for c in g["reward_landscape"]["cells"]])
        tau, count = landscape_matrix(g, n, l)
        fig = Figure(figsize=(max(6.0, 0.55 * n + 2.5), 0.5 * l + 2.2), dpi=100)
        FigureCanvasAgg(fig)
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
        title = f"{g['system']} in {g['world']}" + (f", cell {g['cell']}" if g.get("cell") else "")
        ax.set_title(f"reward landscape: {title} (iterations in cells; box: most common final argmax P)",
                     fontsize=8)
        fig.tight_layout()
        name = landscape_name(g)
        fig.savefig(out / name)
        names.append(name)
    return names
