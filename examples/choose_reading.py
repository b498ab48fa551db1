"""Choose the reading of the RL rules from the readings study (docs/assumptions.md, "The readings study").

Reads a finished ``examples/rl-readings.yaml`` results directory (``runs.jsonl``) and applies
the procedure written down before the runs were read:

1. only I_D's runs (the study runs nothing else); a cell is feasible when at least
   ``COMPLETION`` (90 %) of its runs finish (the paper: none of I_D's runs was bad);
2. targets from I_D-only evidence (:data:`TARGETS`): T 218 s and sigma 21 (Table 5), the
   idiotypic difference 21 % (Table 5's mu; ref. [3]'s about 20 % agrees) and 31 % in
   stalls (Section 6);
3. each target's term is |cell mean - target| / scale, the scale being the spread of the
   metric's cell means across all cells (their standard deviation), floored at the
   standard error of one cell's mean (the pooled within-cell standard deviation over
   sqrt of the median runs per cell), so that no target dominates and a metric the
   readings do not move cannot dominate by noise;
4. the feasible cell of least distance (the sum of the terms) is the chosen reading.

Writes ``DIR/readings_choice.csv`` (every cell, feasible first, closest first) and
``DIR/readings_choice.json`` (targets, scales, the chosen cell), prints the ten closest.
Usage: python examples/choose_reading.py DIR
"""
from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

#: I_D in M1 in the paper (Table 5, Section 6) and ref. [3].
TARGETS = {"T": 218.0, "stalls": 21.0, "difference_pct": 21.0, "difference_stall_pct": 31.0}
COMPLETION = 0.9
SYSTEM = "I_D"


def per_run(record: dict) -> dict[str, float]:
    """The metrics of one run (NaN where undefined: no stall iterations)."""
    stall = record.get("idiotypic_difference_stall")
    return {"T": float(record["T"]), "stalls": float(record["stalls"]),
            "difference_pct": 100.0 * float(record["mu_rate"]),
            "difference_stall_pct": math.nan if stall is None else 100.0 * float(stall)}


def load_cells(results: Path) -> tuple[list[str], dict[tuple, list[dict]]]:
    """The axes and the records of each cell (axis values in the axes' order)."""
    cells: dict[tuple, list[dict]] = {}
    axes: list[str] = []
    with open(results / "runs.jsonl", encoding="utf-8") as fh:
        for line in fh:
            if not line.strip():
                continue
            rec = json.loads(line)
            if rec["system"] != SYSTEM:
                continue
            axes = axes or list(rec.get("cell", {}))
            key = tuple(json.dumps(rec.get("cell", {}).get(a)) for a in axes)
            cells.setdefault(key, []).append(rec)
    if not cells:
        raise SystemExit(f"{results}/runs.jsonl: no runs of {SYSTEM}")
    return axes, cells


def scales(cells: dict[tuple, list[dict]]) -> dict[str, dict[str, float]]:
    """Per metric: the spread of the cell means, the standard error floor and the scale used."""
    out = {}
    n_median = float(np.median([len(r) for r in cells.values()]))
    for m in TARGETS:
        means, devs, dof = [], 0.0, 0
        for recs in cells.values():
            v = np.array([per_run(r)[m] for r in recs])
            v = v[np.isfinite(v)]
            if len(v):
                means.append(float(v.mean()))
            if len(v) > 1:
                devs += float(((v - v.mean()) ** 2).sum())
                dof += len(v) - 1
        spread = float(np.std(means, ddof=1)) if len(means) > 1 else 0.0
        floor = math.sqrt(devs / dof) / math.sqrt(n_median) if dof else 0.0
        out[m] = {"spread": spread, "se_floor": floor, "scale": max(spread, floor, 1e-12)}
    return out


def score_cells(axes: list[str], cells: dict[tuple, list[dict]]) -> tuple[list[dict], dict]:
    """Every cell's metrics, terms and distance, feasible cells first, closest first."""
    sc = scales(cells)
    rows = []
    for key, recs in cells.items():
        row: dict = {a: json.loads(v) for a, v in zip(axes, key)}
        row["n"] = len(recs)
        row["completed_pct"] = 100.0 * sum(bool(r["completed"]) for r in recs) / len(recs)
        row["feasible"] = row["completed_pct"] >= 100.0 * COMPLETION - 1e-9
        distance = 0.0
        for m, target in TARGETS.items():
            v = np.array([per_run(r)[m] for r in recs])
            v = v[np.isfinite(v)]
            mean = float(v.mean()) if len(v) else math.nan
            term = abs(mean - target) / sc[m]["scale"] if len(v) else math.inf
            row[m], row[f"term_{m}"] = mean, term
            distance += term
        row["distance"] = distance
        rows.append(row)
    rows.sort(key=lambda r: (not r["feasible"], r["distance"]))
    return rows, sc


def main(argv: list[str]) -> None:
    if len(argv) != 1:
        raise SystemExit(__doc__.strip().splitlines()[-1])
    results = Path(argv[0])
    axes, cells = load_cells(results)
    rows, sc = score_cells(axes, cells)
    with open(results / "readings_choice.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    chosen = rows[0] if rows[0]["feasible"] else None
    (results / "readings_choice.json").write_text(json.dumps(
        {"targets": TARGETS, "completion": COMPLETION, "scales": sc, "axes": axes,
         "feasible_cells": sum(r["feasible"] for r in rows), "cells": len(rows), "chosen": chosen},
        indent=2), encoding="utf-8")
    cols = axes + ["n", "completed_pct", *TARGETS, "distance"]
    print("| " + " | ".join(cols) + " |\n|" + "---|" * len(cols))
    for r in rows[:10]:
        print("| " + " | ".join(f"{r[c]:.4g}" if isinstance(r[c], float) else str(r[c]) for c in cols) + " |")
    print("scales: " + ", ".join(f"{m} {v['scale']:.2f} (spread {v['spread']:.2f}, se {v['se_floor']:.2f})"
                                 for m, v in sc.items()))
    print("chosen: " + (", ".join(f"{a}={chosen[a]}" for a in axes) if chosen else
                        "none: no cell completes 90 % of its runs"))


if __name__ == "__main__":
    main(sys.argv[1:])
