"""``arbiter compare A B [C ...]``'s files: ``compare.md``, ``compare.csv`` and ``compare.png``.

The comparison itself (matching, intervals, tests) is :mod:`arbiter_core.results.comparison`;
this module draws it and writes the files.
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.results.comparison import METRICS, compare, compare_csv, compare_markdown
from arbiter_core.results.files import write_text
from arbiter_core.views.plotting import figure

MD_FILE, CSV_FILE, PLOT_FILE = "compare.md", "compare.csv", "compare.png"
#: The plot shows at most this many keys (the first ones); the CSV has them all.
MAX_PLOTTED = 40


def compare_figure(result: Mapping[str, Any]) -> Any:
    """One panel per metric: each shared key's mean and interval per directory, side by side
    (the first :data:`MAX_PLOTTED` keys)."""
    labels, shared = result["labels"], result["shared"][:MAX_PLOTTED]
    fig = figure(max(5.0, 0.5 * len(shared) * len(labels) + 2.5), 6.0)
    fig.set_layout_engine("constrained")
    axes = fig.subplots(len(METRICS), 1, sharex=True, squeeze=False)[:, 0]
    width = 0.8 / len(labels)
    names = [" / ".join(p for p in (k[0], k[1], k[3]) if p) for k in shared]
    for ax, (metric, heading) in zip(axes, METRICS):
        for i, label in enumerate(labels):
            rows = [next(r for r in result["rows"] if r["metric"] == metric and r["directory"] == label and
                         [r["cell"], r["stage"], r["world"], r["system"]] == k) for k in shared]
            x = np.arange(len(shared)) + (i - (len(labels) - 1) / 2) * width
            mean = np.array([r["mean"] for r in rows])
            err = np.array([[r["mean"] - r["low"], r["high"] - r["mean"]] for r in rows]).T
            ax.errorbar(x, mean, yerr=err, fmt="o", ms=4, capsize=3, label=label)
        ax.set_ylabel(heading, fontsize=8)
        ax.tick_params(labelsize=7)
    axes[-1].set_xticks(np.arange(len(shared)), names, rotation=45 if len(shared) > 3 else 0, ha="right"
                        if len(shared) > 3 else "center", fontsize=7)
    axes[0].legend(fontsize=7, loc="best")
    more = len(result["shared"]) - len(shared)
    levels = sorted(set(result["confidence"]))
    level = f"{100 * levels[0]:g} %" if len(levels) == 1 else "each directory's"
    fig.suptitle(f"Means with {level} intervals" +
                 (f" (the first {len(shared)} of {len(result['shared'])})" if more > 0 else ""), fontsize=10)
    return fig


def write_comparison(dirs: Sequence[str | os.PathLike], out_dir: str | os.PathLike, *,
                     plot: bool = True, worlds: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Compare ``dirs`` and write compare.md, compare.csv (and compare.png) into ``out_dir``;
    ``worlds`` maps world names to the names they are matched under
    (:func:`~arbiter_core.results.comparison.compare`)."""
    result = compare(dirs, worlds=worlds)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ArbiterInputError(f"{out}: exists and is not a directory; -o expects a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ArbiterInputError(f"{out}: cannot create the output directory: {exc.strerror or exc}") from None
    write_text(out / CSV_FILE, compare_csv(result))
    if plot:
        compare_figure(result).savefig(out / PLOT_FILE)
    write_text(out / MD_FILE, compare_markdown(result, CSV_FILE, PLOT_FILE if plot else None))
    result["files"] = [str(out / n) for n in (MD_FILE, CSV_FILE) + ((PLOT_FILE,) if plot else ())]
    return result
