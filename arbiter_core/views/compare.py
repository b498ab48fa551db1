"""``arbiter compare A B [C ...]``: the results of several experiments side by side.

Runs are matched on (cell, stage, world, system): a sweep's cell id (empty outside a
sweep), the stage, its world and the system label. Only keys every directory has are
compared; the others are listed. Per key and metric (T and sigma per run; F is left
out, since each directory's phi of Eq. 17 differs) every directory gets its mean with
a seeded percentile bootstrap interval (:func:`~arbiter_core.results.intervals.bootstrap_mean_ci`),
and every directory after the first its difference from the first with a two-sided
Welch t-test and a two-sided Mann-Whitney U test, each Holm-adjusted over the rows of
that metric and pair of directories.

Writes ``compare.md``, ``compare.csv`` and ``compare.png`` into the output directory.
"""
from __future__ import annotations

import csv
import io
import math
import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.results.intervals import bootstrap_mean_ci, holm
from arbiter_core.results.reader import load_output
from arbiter_core.results.stats import CONFIDENCE, N_BOOT, ci_seed

#: The per-run metrics compared, with their headings.
METRICS = (("T", "T (s)"), ("stalls", "σ (stalls)"))
CSV_COLUMNS = ("cell", "stage", "world", "system", "metric", "directory", "n", "mean", "low", "high",
               "baseline", "difference", "welch_p", "welch_p_holm", "mannwhitney_p", "mannwhitney_p_holm")
MD_FILE, CSV_FILE, PLOT_FILE = "compare.md", "compare.csv", "compare.png"
#: The plot shows at most this many keys (the first ones); the CSV has them all.
MAX_PLOTTED = 40

Key = tuple[str, str, str, str]


def _cell_of(record: Mapping[str, Any], config: Mapping[str, Any]) -> str:
    if "sweep" not in config:
        return ""
    cell = record.get("cell") or {}
    return ", ".join(f"{k}={cell[k]}" for k in sorted(cell)) if isinstance(cell, dict) else str(cell)


def _samples(out: Path, worlds: Mapping[str, str] | None = None) -> dict[Key, list[Mapping[str, Any]]]:
    """A directory's records by key, the keys in the config's order of stages and systems;
    a world named in ``worlds`` is matched under the name it maps to (``irsim:M1`` as ``M1``)."""
    worlds = worlds or {}
    meta, records = load_output(out)
    config = meta.get("config") or {}
    by_key: dict[Key, list[Mapping[str, Any]]] = {}
    for r in records:  # read_runs gives them in run-id order
        world = str(r.get("world"))
        key = (_cell_of(r, config), str(r.get("stage")), worlds.get(world, world), str(r.get("system")))
        by_key.setdefault(key, []).append(r)
    base = config.get("cells", [{}])[0].get("config", config) if "sweep" in config else config
    stages = [s.get("name") for s in base.get("stages") or []]
    systems = list(base.get("systems") or {})

    def rank(key: Key) -> tuple[Any, ...]:
        return (key[0], stages.index(key[1]) if key[1] in stages else len(stages), key[1],
                systems.index(key[3]) if key[3] in systems else len(systems), key[3])

    return {k: by_key[k] for k in sorted(by_key, key=rank)}


def _labels(dirs: Sequence[Path]) -> list[str]:
    names = [d.name or str(d) for d in dirs]
    return [str(d) if names.count(n) > 1 else n for d, n in zip(dirs, names)]


def welch_two_sided(x: Sequence[float], y: Sequence[float]) -> float | None:
    """Two-sided p of Welch's t-test of equal means; None when undefined (fewer than 2
    values on a side, or neither side varies and the means are equal); 0 when neither
    side varies and the means differ."""
    from scipy import stats
    a, b = np.asarray(x, float), np.asarray(y, float)
    if a.size < 2 or b.size < 2:
        return None
    if float(np.ptp(a)) == 0.0 and float(np.ptp(b)) == 0.0:
        return None if a[0] == b[0] else 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        p = float(stats.ttest_ind(a, b, equal_var=False).pvalue)
    return None if math.isnan(p) else p


def mann_whitney(x: Sequence[float], y: Sequence[float]) -> float | None:
    """Two-sided p of the Mann-Whitney U test; None without a value on a side, 1 when every value is equal."""
    from scipy import stats
    a, b = np.asarray(x, float), np.asarray(y, float)
    if a.size == 0 or b.size == 0:
        return None
    if float(np.ptp(np.concatenate([a, b]))) == 0.0:
        return 1.0
    p = float(stats.mannwhitneyu(a, b, alternative="two-sided").pvalue)
    return None if math.isnan(p) else p


def compare(dirs: Sequence[str | os.PathLike], *, confidence: float = CONFIDENCE, n_boot: int = N_BOOT,
            seed: int = 0, worlds: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The comparison of two or more results directories (see the module docstring):
    ``{"directories", "shared", "unmatched", "rows"}``, ``rows`` one per key, metric
    and directory in :data:`CSV_COLUMNS`."""
    paths = [Path(d) for d in dirs]
    if len(paths) < 2:
        raise ArbiterInputError(f"expected at least two results directories, got {len(paths)}")
    samples = [_samples(p, worlds) for p in paths]
    labels = _labels(paths)
    shared = [k for k in samples[0] if all(k in s for s in samples[1:])]
    if not shared:
        raise ArbiterInputError(f"{', '.join(map(str, paths))} have no (cell, stage, world, system) "
                                f"in common; nothing to compare")
    every = dict.fromkeys(k for s in samples for k in s)
    unmatched = [{"key": list(k), "in": [lab for lab, s in zip(labels, samples) if k in s]}
                 for k in every if k not in shared]
    rows: list[dict[str, Any]] = []
    for metric, _ in METRICS:
        family: dict[int, list[dict[str, Any]]] = {i: [] for i in range(1, len(paths))}
        for key in shared:
            base = [float(r[metric]) for r in samples[0][key]]
            for i, (label, s) in enumerate(zip(labels, samples)):
                values = [float(r[metric]) for r in s[key]]
                ci = bootstrap_mean_ci(values, confidence=confidence, n_boot=n_boot,
                                       seed=ci_seed(seed, "/".join(key), label, metric))
                row = dict(zip(CSV_COLUMNS[:6], (*key, metric, label)))
                row.update(n=len(values), mean=float(np.mean(values)), low=ci[0], high=ci[1],
                           baseline=labels[0] if i else None, difference=None, welch_p=None,
                           welch_p_holm=None, mannwhitney_p=None, mannwhitney_p_holm=None)
                if i:
                    row.update(difference=row["mean"] - float(np.mean(base)), welch_p=welch_two_sided(values, base),
                               mannwhitney_p=mann_whitney(values, base))
                    family[i].append(row)
                rows.append(row)
        for members in family.values():  # Holm over the rows of one metric and pair of directories
            for test in ("welch_p", "mannwhitney_p"):
                for row, p in zip(members, holm([m[test] for m in members])):
                    row[f"{test}_holm"] = p
    return {"directories": [str(p) for p in paths], "labels": labels, "shared": [list(k) for k in shared],
            "unmatched": unmatched, "rows": rows, "confidence": confidence, "n_boot": n_boot}


def _fmt(value: Any, digits: int) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.{digits}f}" if math.isfinite(value) else "n/a"
    return str(value)


def _p(value: float | None) -> str:
    return "n/a" if value is None else (f"{value:.3f}" if value >= 0.001 else "< 0.001")


def compare_markdown(result: Mapping[str, Any]) -> str:
    """compare.md: one table per metric, a row per shared key: each directory's mean
    [interval] (n), then each later directory's difference and p-values (Holm)."""
    labels = result["labels"]
    sweep = any(k[0] for k in result["shared"])
    lines = ["# Comparison", "", "Directories (the first is the baseline):", ""]
    lines += [f"{i + 1}. `{d}` ({lab})" for i, (d, lab) in enumerate(zip(result["directories"], labels))]
    lines += ["", f"Matched on (cell, stage, world, system): {len(result['shared'])} shared. Each cell: mean "
              f"[low, high] (n), a {100 * result['confidence']:g} % percentile bootstrap interval "
              f"({result['n_boot']} resamples, seeded). Δ = mean minus the baseline's; p: two-sided Welch t "
              "and Mann-Whitney U, in brackets Holm-adjusted over the rows of the table.", ""]
    key_heads = (["Cell"] if sweep else []) + ["Stage", "World", "System"]
    for metric, heading in METRICS:
        digits = 0 if metric == "T" else 1
        heads = key_heads + labels + [h for lab in labels[1:] for h in (f"Δ {lab}", f"Welch p {lab}", f"MW p {lab}")]
        lines += [f"## {heading}", "", "| " + " | ".join(heads) + " |",
                  "|" + "|".join("---" if i < len(key_heads) else "---:" for i in range(len(heads))) + "|"]
        for key in result["shared"]:
            mine = [r for r in result["rows"] if r["metric"] == metric and
                    [r["cell"], r["stage"], r["world"], r["system"]] == key]
            cells = ([key[0]] if sweep else []) + key[1:]
            cells += [f"{_fmt(r['mean'], digits)} [{_fmt(r['low'], digits)}, {_fmt(r['high'], digits)}] ({r['n']})"
                      for r in mine]
            for r in mine[1:]:
                cells += [f"{r['difference']:+.{digits}f}", f"{_p(r['welch_p'])} ({_p(r['welch_p_holm'])})",
                          f"{_p(r['mannwhitney_p'])} ({_p(r['mannwhitney_p_holm'])})"]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    if result["unmatched"]:
        lines += ["## Not compared", "", "In some of the directories only:", ""]
        lines += [f"- {' / '.join(p for p in u['key'] if p)}: in {', '.join(u['in'])}" for u in result["unmatched"]]
        lines.append("")
    lines += [f"All rows: [{CSV_FILE}]({CSV_FILE}). ![comparison]({PLOT_FILE})", ""]
    return "\n".join(lines)


def compare_csv(result: Mapping[str, Any]) -> str:
    """compare.csv: one row per key, metric and directory (:data:`CSV_COLUMNS`)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for r in result["rows"]:
        w.writerow(["" if r[k] is None else r[k] for k in CSV_COLUMNS])
    return buf.getvalue()


def compare_figure(result: Mapping[str, Any]) -> Any:
    """One panel per metric: each shared key's mean and interval per directory, side by side
    (the first :data:`MAX_PLOTTED` keys)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    labels, shared = result["labels"], result["shared"][:MAX_PLOTTED]
    fig = Figure(figsize=(max(5.0, 0.5 * len(shared) * len(labels) + 2.5), 6.0), dpi=110,
                 layout="constrained")
    FigureCanvasAgg(fig)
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
    fig.suptitle(f"Means with {100 * result['confidence']:g} % intervals" +
                 (f" (the first {len(shared)} of {len(result['shared'])})" if more > 0 else ""), fontsize=10)
    return fig


def write_comparison(dirs: Sequence[str | os.PathLike], out_dir: str | os.PathLike, *,
                     plot: bool = True, worlds: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Compare ``dirs`` and write compare.md, compare.csv (and compare.png) into ``out_dir``;
    ``worlds`` maps world names to the names they are matched under (see :func:`compare`)."""
    result = compare(dirs, worlds=worlds)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ArbiterInputError(f"{out}: exists and is not a directory; -o expects a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ArbiterInputError(f"{out}: cannot create the output directory: {exc.strerror or exc}") from None
    (out / CSV_FILE).write_text(compare_csv(result), encoding="utf-8")
    if plot:
        compare_figure(result).savefig(out / PLOT_FILE)
    (out / MD_FILE).write_text(compare_markdown(result), encoding="utf-8")
    result["files"] = [str(out / n) for n in (MD_FILE, CSV_FILE) + ((PLOT_FILE,) if plot else ())]
    return result
