"""The comparison of several results directories (``arbiter compare A B [C ...]``).

Runs are matched on (cell, stage, world, system): a sweep's cell (empty outside a
sweep), the stage, its world and the system label. Only keys every directory has are
compared; the others are listed. Per key and metric (T and sigma per run; F is left
out, since each directory's phi of Eq. 17 differs) every directory gets its mean with
the interval its own report gives (:func:`~arbiter_core.results.intervals.mean_interval`:
the directory's seed, confidence and resamples), and every directory after the first
its difference from the first with a two-sided Welch t-test and a two-sided
Mann-Whitney U test, each Holm-adjusted over the rows of that metric and pair of
directories. :func:`compare_markdown` and :func:`compare_csv` write it through
:mod:`arbiter_core.results.tables`; the figure and the files are
:mod:`arbiter_core.views.compare`.
"""
from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments.metrics import CONFIDENCE, N_BOOT
from arbiter_core.experiments.output import run_cell, run_config
from arbiter_core.results.intervals import holm, mean_interval, stage_coordinate
from arbiter_core.results.reader import load_output
from arbiter_core.results.tables import csv_text, fmt, fmt_p, grid_markdown

#: The per-run metrics compared, with their headings.
METRICS = (("T", "T (s)"), ("stalls", "σ (stalls)"))
CSV_COLUMNS = ("cell", "stage", "world", "system", "metric", "directory", "n", "mean", "low", "high",
               "baseline", "difference", "welch_p", "welch_p_holm", "mannwhitney_p", "mannwhitney_p_holm")
#: Digits of each metric's means in compare.md.
DIGITS = {"T": 0, "stalls": 1}

Key = tuple[str, str, str, str]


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


class Directory:
    """One results directory as compared: its records by key (in the config's order of
    stages and systems) and the interval settings its own report uses."""

    def __init__(self, path: Path, worlds: Mapping[str, str] | None = None):
        self.path = path
        self.meta, records = load_output(path)
        config = self.meta.get("config") or {}
        self.swept = "sweep" in config
        report = config.get("report") or {}
        self.confidence = float(report.get("confidence", CONFIDENCE))
        self.n_boot = int(report.get("bootstrap", N_BOOT))
        worlds = worlds or {}
        by_key: dict[Key, list[Mapping[str, Any]]] = {}
        for r in records:  # read_runs gives them in run-id order
            world = str(r.get("world"))
            key = (self.cell_label(r), str(r.get("stage")), worlds.get(world, world), str(r.get("system")))
            by_key.setdefault(key, []).append(r)
        base = config.get("cells", [{}])[0].get("config", config) if self.swept else config
        stages = [s.get("name") for s in base.get("stages") or []]
        systems = list(base.get("systems") or {})

        def rank(key: Key) -> tuple[Any, ...]:
            return (key[0], stages.index(key[1]) if key[1] in stages else len(stages), key[1],
                    systems.index(key[3]) if key[3] in systems else len(systems), key[3])

        self.samples = {k: by_key[k] for k in sorted(by_key, key=rank)}

    def cell_label(self, record: Mapping[str, Any]) -> str:
        """The cell a record is matched under: ``axis=value`` pairs in axis-name order ("" outside a sweep)."""
        if not self.swept:
            return ""
        cell = record.get("cell") or {}
        return ", ".join(f"{k}={cell[k]}" for k in sorted(cell)) if isinstance(cell, dict) else str(cell)

    def interval(self, key: Key, metric: str) -> tuple[float, float] | None:
        """The interval of ``metric``'s mean over the runs of ``key``, as this directory's report gives it."""
        records = self.samples[key]
        first = records[0]
        cell = run_cell(self.meta["config"], first) if self.swept else None
        seed = int(run_config(self.meta, first).get("seed") or 0) if self.meta.get("config") else 0
        stage = stage_coordinate(str(first.get("stage")), None if cell is None else str(cell["id"]))
        return mean_interval([float(r[metric]) for r in records], seed, stage, str(first.get("system")), metric,
                             confidence=self.confidence, n_boot=self.n_boot)


def world_hint(samples: Sequence[Mapping[Key, Any]]) -> str:
    """When the directories share keys but for the world's name (the same maze on two
    simulators: ``irsim:M1`` and ``M1``), the ``--world`` options that would match them."""
    first = {k[2] for k in samples[0]}
    pairs: dict[str, str] = {}
    for s in samples[1:]:
        for k in s:
            base = k[2].rsplit(":", 1)[-1]
            if k[2] not in first and base in first:
                pairs[k[2]] = base
            elif k[2] not in first:
                pairs.update({w: k[2] for w in first if w.rsplit(":", 1)[-1] == k[2]})
    if not pairs:
        return ""
    options = " ".join(f"--world {name}={alias}" for name, alias in sorted(pairs.items()))
    return f"; their worlds are one maze under two names: match them with {options}"


def _labels(dirs: Sequence[Path]) -> list[str]:
    names = [d.name or str(d) for d in dirs]
    return [str(d) if names.count(n) > 1 else n for d, n in zip(dirs, names)]


def compare(dirs: Sequence[str | os.PathLike], *, worlds: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The comparison of two or more results directories (see the module docstring):
    ``{"directories", "labels", "shared", "unmatched", "rows", "confidence", "n_boot"}``,
    ``rows`` one per key, metric and directory in :data:`CSV_COLUMNS`; ``worlds`` maps world
    names to the names they are matched under (``irsim:M1`` as ``M1``)."""
    paths = [Path(d) for d in dirs]
    if len(paths) < 2:
        raise ArbiterInputError(f"expected at least two results directories, got {len(paths)}")
    opened = [Directory(p, worlds) for p in paths]
    samples = [d.samples for d in opened]
    labels = _labels(paths)
    shared = [k for k in samples[0] if all(k in s for s in samples[1:])]
    if not shared:
        raise ArbiterInputError(f"{', '.join(map(str, paths))} have no (cell, stage, world, system) "
                                f"in common; nothing to compare{world_hint(samples)}")
    every = dict.fromkeys(k for s in samples for k in s)
    unmatched = [{"key": list(k), "in": [lab for lab, s in zip(labels, samples) if k in s]}
                 for k in every if k not in shared]
    rows: list[dict[str, Any]] = []
    for metric, _ in METRICS:
        family: dict[int, list[dict[str, Any]]] = {i: [] for i in range(1, len(paths))}
        for key in shared:
            base = [float(r[metric]) for r in samples[0][key]]
            for i, (label, d) in enumerate(zip(labels, opened)):
                values = [float(r[metric]) for r in d.samples[key]]
                ci = d.interval(key, metric)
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
            "unmatched": unmatched, "rows": rows, "confidence": [d.confidence for d in opened],
            "n_boot": [d.n_boot for d in opened]}


def settings_text(result: Mapping[str, Any]) -> str:
    """The interval level and resamples, once when every directory has the same, else per directory."""
    pairs = list(zip(result["confidence"], result["n_boot"]))
    if len(set(pairs)) == 1:
        c, n = pairs[0]
        return f"a {100 * c:g} % percentile bootstrap interval ({n} resamples)"
    each = "; ".join(f"{lab}: {100 * c:g} %, {n} resamples" for lab, (c, n) in zip(result["labels"], pairs))
    return f"a percentile bootstrap interval at each directory's own settings ({each})"


def compare_markdown(result: Mapping[str, Any], csv_name: str = "compare.csv", figure: str | None = None) -> str:
    """compare.md: one table per metric, a row per shared key: each directory's mean
    [interval] (n), then each later directory's difference and p-values (Holm); the CSV
    ``csv_name`` and the plot ``figure`` (file names beside it) are linked below."""
    labels = result["labels"]
    sweep = any(k[0] for k in result["shared"])
    lines = ["# Comparison", "", "Directories (the first is the baseline):", ""]
    lines += [f"{i + 1}. `{d}` ({lab})" for i, (d, lab) in enumerate(zip(result["directories"], labels))]
    lines += ["", f"Matched on (cell, stage, world, system): {len(result['shared'])} shared. Each cell: mean "
              f"[low, high] (n), {settings_text(result)}, seeded as the directory's own report seeds it. "
              "Δ = mean minus the baseline's; p: two-sided Welch t "
              "and Mann-Whitney U, in brackets Holm-adjusted over the rows of the table.", ""]
    key_heads = (["Cell"] if sweep else []) + ["Stage", "World", "System"]
    for metric, heading in METRICS:
        digits = DIGITS[metric]
        heads = key_heads + labels + [h for lab in labels[1:] for h in (f"Δ {lab}", f"Welch p {lab}", f"MW p {lab}")]
        body = []
        for key in result["shared"]:
            mine = [r for r in result["rows"] if r["metric"] == metric and
                    [r["cell"], r["stage"], r["world"], r["system"]] == key]
            cells = ([key[0]] if sweep else []) + key[1:]
            cells += [f"{fmt(r['mean'], digits)} [{fmt(r['low'], digits)}, {fmt(r['high'], digits)}] ({r['n']})"
                      for r in mine]
            for r in mine[1:]:
                cells += [f"{r['difference']:+.{digits}f}", f"{fmt_p(r['welch_p'])} ({fmt_p(r['welch_p_holm'])})",
                          f"{fmt_p(r['mannwhitney_p'])} ({fmt_p(r['mannwhitney_p_holm'])})"]
            body.append(cells)
        lines += [f"## {heading}", "", grid_markdown(heads, body, right=range(len(key_heads), len(heads)))]
    if result["unmatched"]:
        lines += ["## Not compared", "", "In some of the directories only:", ""]
        lines += [f"- {' / '.join(p for p in u['key'] if p)}: in {', '.join(u['in'])}" for u in result["unmatched"]]
        lines.append("")
    lines += [f"All rows: [{csv_name}]({csv_name})." + (f" ![comparison]({figure})" if figure else ""), ""]
    return "\n".join(lines)


def compare_csv(result: Mapping[str, Any]) -> str:
    """compare.csv: one row per key, metric and directory (:data:`CSV_COLUMNS`)."""
    return csv_text(result["rows"], CSV_COLUMNS)
