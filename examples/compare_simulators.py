"""Tables 5 and 6 of two results directories side by side, and whether they differ.

    python examples/compare_simulators.py results/paper results/paper-irsim [--names maze,IR-SIM]

Rows are matched by stage and system (the worlds' names may differ: M1 and irsim:M1). For
each row: mean T, sigma and F (Eqs. 16-17, phi from each directory's own stage), the share of
runs completed, Table 6's significance level of each system against the reference in each
directory, and the two-sided Welch p of "the two simulators give the same mean" with its
Holm-adjusted value over all rows and metrics. Then each stage's ranking by mean F in both,
with Spearman's rank correlation. Prints Markdown.
"""
from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy import stats

from arbiter_core.experiments.metrics import fitness, phi_of
from arbiter_core.results.stats import significance

METRICS = ("T", "stalls", "F")


def load(out: Path) -> tuple[dict, str]:
    """{(stage, system): {"T": [...], "stalls": [...], "F": [...], "done": [...]}} and the reference."""
    meta = json.loads((out / "experiment.json").read_text())
    records = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines() if line.strip()]
    by_stage = defaultdict(list)
    for r in records:
        by_stage[r["stage"]].append(r)
    rows: dict = {}
    for stage, recs in by_stage.items():
        T = np.array([r["T"] for r in recs], float)
        s = np.array([r["stalls"] for r in recs], float)
        F = fitness(T, s, phi_of(T, s))
        for r, f in zip(recs, F):
            row = rows.setdefault((stage, r["system"]), {"T": [], "stalls": [], "F": [], "done": []})
            row["T"].append(r["T"])
            row["stalls"].append(r["stalls"])
            row["F"].append(float(f))
            row["done"].append(bool(r["completed"]))
    reference = (meta.get("config") or {}).get("reference") or "I_D"
    return rows, reference


def holm(ps: list[float]) -> list[float]:
    """Holm's step-down adjustment of ``ps``."""
    order = np.argsort(ps)
    out, running = [0.0] * len(ps), 0.0
    for k, i in enumerate(order):
        running = max(running, min(1.0, (len(ps) - k) * ps[i]))
        out[i] = running
    return out


def fmt(x: float | None, digits: int = 0) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--names", default="A,B")
    args = ap.parse_args()
    na, nb = args.names.split(",")
    (ra, refa), (rb, refb) = load(Path(args.a)), load(Path(args.b))
    keys = [k for k in ra if k in rb]
    tests = {(k, m): float(stats.ttest_ind(ra[k][m], rb[k][m], equal_var=False).pvalue)
             for k in keys for m in METRICS if np.ptp(ra[k][m] + rb[k][m]) > 0}
    adjusted = dict(zip(tests, holm(list(tests.values()))))
    print(f"| Stage | System | T {na} | T {nb} | σ {na} | σ {nb} | F {na} | F {nb} | Done % {na} | Done % {nb} "
          f"| p (T, σ, F) | Holm p (T, σ, F) |")
    print("|---|---|" + "---:|" * 10)
    for k in keys:
        a, b = ra[k], rb[k]
        cells = [fmt(np.mean(x[m]), 1 if m == "stalls" else 0) for m in METRICS for x in (a, b)]
        done = [fmt(100 * np.mean(x["done"])) for x in (a, b)]
        p = ", ".join(fmt(tests.get((k, m)), 3) for m in METRICS)
        h = ", ".join(fmt(adjusted.get((k, m)), 3) for m in METRICS)
        print(f"| {k[0]} | {k[1]} | " + " | ".join(cells + done) + f" | {p} | {h} |")
    print()
    print(f"Table 6 (100 (1 - p), one-tailed Welch, worse than {refa}): {na} / {nb}")
    print()
    print("| Stage | System | T | σ | F |")
    print("|---|---|---:|---:|---:|")
    for k in keys:
        if k[1] in (refa, refb) or (k[0], refa) not in ra or (k[0], refb) not in rb:
            continue
        cells = [f"{fmt(significance(ra[k][m], ra[(k[0], refa)][m]), 1)} / "
                 f"{fmt(significance(rb[k][m], rb[(k[0], refb)][m]), 1)}" for m in METRICS]
        print(f"| {k[0]} | {k[1]} | " + " | ".join(cells) + " |")
    print()
    for stage in sorted({k[0] for k in keys}):
        systems = [k[1] for k in keys if k[0] == stage]
        fa = [np.mean(ra[(stage, s)]["F"]) for s in systems]
        fb = [np.mean(rb[(stage, s)]["F"]) for s in systems]
        rank = lambda f: ", ".join(s for _, s in sorted(zip(f, systems)))  # noqa: E731
        line = f"Stage {stage}, by mean F (best first): {na}: {rank(fa)}; {nb}: {rank(fb)}"
        if len(systems) > 2:
            rho, p = stats.spearmanr(fa, fb)
            line += f"; Spearman rho = {rho:.2f} (p = {p:.3f})"
        print(line)


if __name__ == "__main__":
    main()
