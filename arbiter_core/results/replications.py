"""The replication as a distribution over seeds: the paper's protocol run K times.

An experiment with ``replications: K`` runs its whole protocol once per derived seed into
one directory; each record names its ``replication`` (0 .. K-1). From those records:

* :func:`replication_tables`: Tables 5 and 6 of every replication on its own
  (:func:`arbiter_core.results.stats.analyse`, with that replication's phi and choice of
  system for a later stage);
* :func:`rank_distribution`: per system, its rank by mean F among the learners (systems
  that are not baselines) of a stage in each replication: how often it is the best,
  its median rank, the histogram;
* :func:`pooled_table5` and :func:`pooled_table6`: Tables 5 and 6 over the runs of every
  replication together (each run's F with its own replication's phi; Table 5's
  intervals and Table 6's tests over the pooled runs);
* :func:`power`: how often each of the paper's claims holds at the paper's design (12
  runs per system): the share of replications where it held, and by resampling the
  pooled runs, the share at other numbers of runs per system and the smallest number of
  those at which it holds in :data:`POWER_GOAL` of the resamples.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.results.intervals import ci_seed, holm, mean_interval, wilson_ci
from arbiter_core.results.stall_effect import stall_effect
from arbiter_core.results.stats import METRICS6, analyse, arbiter_statistics, lockin_totals, welch_p

#: The stage coordinate of the pooled intervals' seeds (:func:`~arbiter_core.results.intervals.ci_seed`).
POOLED = "replications/{stage}"

#: The share of resamples at which a claim counts as holding reliably (80 %).
POWER_GOAL = 0.8
#: The numbers of runs per system the resampling tries.
POWER_RUNS = (6, 12, 24, 48, 96, 192, 384)
#: Resamples per number of runs.
POWER_RESAMPLES = 1000
#: Table 6's significance level of the paper's claims (one-tailed, per cent).
CLAIM_LEVEL = 95.0


def by_replication(records: Iterable[Mapping[str, Any]]) -> dict[int, list[Mapping[str, Any]]]:
    """The records of each replication, by its index, in ascending order."""
    out: dict[int, list[Mapping[str, Any]]] = {}
    for r in records:
        out.setdefault(replication_of(r), []).append(r)
    return dict(sorted(out.items()))


def replication_of(record: Mapping[str, Any]) -> int:
    """The replication a record belongs to: its ``replication``, or its cell's."""
    if "replication" in record:
        return int(record["replication"])
    return int((record.get("cell") or {})["replication"])


def replication_tables(reps: Mapping[int, Sequence[Mapping[str, Any]]], seeds: Mapping[int, int], *,
                       stages: Sequence[tuple[str, str]], reference: str | None, order: Sequence[str],
                       baselines: Iterable[str] = (), **intervals: Any) -> dict[int, dict[str, Any]]:
    """Every replication's :func:`~arbiter_core.results.stats.analyse`, seeded by its own seed."""
    return {k: analyse(rs, stages=stages, reference=reference, order=order, seed=seeds[k],
                       baselines=baselines, **intervals) for k, rs in reps.items()}


def run_rows(tables: Mapping[int, Mapping[str, Any]],
             reps: Mapping[int, Sequence[Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """One row per run of every replication: its record with its replication's F, good and bad."""
    rows = []
    for k, result in tables.items():
        scored = {run["run_id"]: run for st in result["stages"] for run in st["runs"]}
        for r in reps[k]:
            s = scored[r["run_id"]]
            rows.append({**r, "F": s["F"], "good": s["good"], "bad": s["bad"]})
    return rows


def rank_distribution(tables: Mapping[int, Mapping[str, Any]], stage: str,
                      baselines: Iterable[str] = ()) -> list[dict[str, Any]]:
    """Per learner of ``stage`` (baselines left out): its rank by mean F (1 = lowest, ties
    share the better rank) in every replication that ran it, how often it is first, its
    median rank and the histogram of ranks."""
    base = set(baselines)
    ranks: dict[str, list[int]] = {}
    for result in tables.values():
        st = next((s for s in result["stages"] if s["stage"] == stage), None)
        if st is None:
            continue
        F = {label: s["F"] for label, s in st["systems"].items() if label not in base}
        for label, f in F.items():
            ranks.setdefault(label, []).append(1 + sum(1 for g in F.values() if g < f))
    out = []
    for label, rs in ranks.items():
        hist = {str(r): rs.count(r) for r in sorted(set(rs))}
        out.append({"stage": stage, "system": label, "replications": len(rs), "best": rs.count(1),
                    "best_pct": 100.0 * rs.count(1) / len(rs), "median_rank": float(np.median(rs)),
                    "mean_rank": float(np.mean(rs)), "ranks": rs, "histogram": hist})
    out.sort(key=lambda r: (r["median_rank"], -r["best"], r["system"]))
    return out


def pooled_table5(rows: Sequence[Mapping[str, Any]], stages: Sequence[tuple[str, str]], order: Sequence[str], *,
                  seed: int, baselines: Iterable[str] = (), confidence: float = 0.95,
                  n_boot: int = 2000) -> list[dict[str, Any]]:
    """Table 5 over the pooled runs: per stage and system the means of T, sigma, F (each run's
    F from its replication) and mu with bootstrap intervals over runs, the shares of good, bad
    and completed runs with Wilson intervals, the arbiters' own statistics (means over the
    runs), the stall effect, the lock-ins and how many replications ran the system there."""
    base = set(baselines)
    out = []
    for stage, world in stages:
        rs = [r for r in rows if r["stage"] == stage]
        for label in dict.fromkeys([*order, *(r["system"] for r in rs)]):
            srs = [r for r in rs if r["system"] == label]
            if not srs:
                continue
            row: dict[str, Any] = {"stage": stage, "world": world, "system": label, "n": len(srs),
                                   "replications": len({replication_of(r) for r in srs}), "baseline": label in base}
            for key, values, scale in (("T", [r["T"] for r in srs], 1.0), ("stalls", [r["stalls"] for r in srs], 1.0),
                                       ("F", [r["F"] for r in srs], 1.0), ("mu_pct", [r["mu_rate"] for r in srs], 100.0)):
                vals = np.array(values, float)
                row[key] = scale * float(vals.mean())
                ci = mean_interval(vals, seed, POOLED.format(stage=stage), label, key, confidence=confidence,
                                   n_boot=n_boot)
                row[f"{key}_ci"] = None if ci is None else [scale * ci[0], scale * ci[1]]
            for key, flags in (("good_pct", [r["good"] for r in srs]), ("bad_pct", [r["bad"] for r in srs]),
                               ("completed_pct", [r["completed"] for r in srs])):
                k = sum(bool(f) for f in flags)
                row[key] = 100.0 * k / len(srs)
                ci = wilson_ci(k, len(srs), confidence=confidence)
                row[f"{key}_ci"] = [100.0 * ci[0], 100.0 * ci[1]]
            for key, field in (("mu_stall_pct", "mu_rate_stall"), ("mu_free_pct", "mu_rate_free")):
                vals = [float(r[field]) for r in srs if r.get(field) is not None]
                row[key] = 100.0 * float(np.mean(vals)) if vals else None
            row.update(stall_effect(srs, confidence=confidence, n_boot=n_boot,
                                    seed=ci_seed(seed, POOLED.format(stage=stage), label, "stall_ratio")))
            row["statistics"] = arbiter_statistics(srs)
            row.update(lockin_totals(srs))
            out.append(row)
    return out


def pooled_table6(rows: Sequence[Mapping[str, Any]], stages: Sequence[tuple[str, str]], reference: str,
                  order: Sequence[str], baselines: Iterable[str] = ()) -> list[dict[str, Any]]:
    """Table 6 over the pooled runs: each system against ``reference`` in the same stage by
    the one-tailed Welch test (:func:`~arbiter_core.results.stats.welch_p`) on T, sigma and F,
    as 100 (1 - p), and after Holm's correction across the stage's competitors."""
    base = set(baselines)
    out = []
    for stage, world in stages:
        rs = [r for r in rows if r["stage"] == stage]
        ref = [r for r in rs if r["system"] == reference]
        if not ref:
            continue
        stage_rows, pvalues = [], {m: [] for m in METRICS6}
        for label in dict.fromkeys([*order, *(r["system"] for r in rs)]):
            srs = [r for r in rs if r["system"] == label]
            if label == reference or not srs:
                continue
            row = {"stage": stage, "world": world, "system": label, "reference": reference, "n": len(srs),
                   "n_reference": len(ref), "baseline": label in base}
            for m in METRICS6:
                p = welch_p([r[m] for r in srs], [r[m] for r in ref])
                row[m] = None if p is None else 100.0 * (1.0 - p)
                if label not in base:
                    pvalues[m].append(p)
            stage_rows.append(row)
        for m in METRICS6:
            for row, p in zip([r for r in stage_rows if not r["baseline"]], holm(pvalues[m])):
                row[f"{m}_holm"] = None if p is None else 100.0 * (1.0 - p)
        out += stage_rows
    return out


# -- power: how often the paper's claims hold -----------------------------------------------------

def comparators(rows: Sequence[Mapping[str, Any]], stage: str, reference: str,
                baselines: Iterable[str] = ()) -> dict[str, list[Mapping[str, Any]]]:
    """The runs of each learner other than ``reference`` in ``stage``, pooled over the
    replications; where the learners differ between replications (a stage that takes the best
    system of an earlier one), all of them pooled as one, :data:`BEST_OF_EARLIER`."""
    base = set(baselines)
    rs = [r for r in rows if r["stage"] == stage and r["system"] != reference and r["system"] not in base]
    per_rep: dict[int, set[str]] = {}
    for r in rs:
        per_rep.setdefault(replication_of(r), set()).add(r["system"])
    if len({frozenset(v) for v in per_rep.values()}) > 1:
        return {BEST_OF_EARLIER: rs}
    return {label: [r for r in rs if r["system"] == label] for label in sorted({r["system"] for r in rs})}


#: The label of a stage's competitor when it is not the same system in every replication.
BEST_OF_EARLIER = "best of the earlier stage"


def _welch_p(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """One-tailed Welch p that mean(x) > mean(y), row by row (resamples x runs)."""
    from scipy.stats import t as student
    n, m = x.shape[1], y.shape[1]
    vx, vy = x.var(axis=1, ddof=1) / n, y.var(axis=1, ddof=1) / m
    se = np.sqrt(vx + vy)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (x.mean(axis=1) - y.mean(axis=1)) / se
        df = (vx + vy) ** 2 / (vx ** 2 / (n - 1) + vy ** 2 / (m - 1))
        p = student.sf(t, df)
    flat = se == 0
    p[flat] = np.where(x.mean(axis=1)[flat] > y.mean(axis=1)[flat], 0.0, 1.0)
    return p


def _draw(values: Sequence[float], n: int, rng: np.random.Generator, resamples: int) -> np.ndarray:
    v = np.asarray(values, float)
    return v[rng.integers(0, len(v), size=(resamples, n))]


def claims(tables: Mapping[int, Mapping[str, Any]], rows: Sequence[Mapping[str, Any]], reference: str,
           stages: Sequence[tuple[str, str]], baselines: Iterable[str] = ()) -> list[dict[str, Any]]:
    """The paper's claims, each with how it went in every replication (``held``, one flag per
    replication that ran it) and the pooled per-run values to resample (``kind``, ``data``):
    the reference is the best learner by mean F in each stage; and each comparison of Table 6
    (a system worse than the reference on T, sigma or F) is significant at :data:`CLAIM_LEVEL`."""
    base = set(baselines)
    out = []
    for stage, world in stages:
        comp = comparators(rows, stage, reference, base)
        mine = [r for r in rows if r["stage"] == stage and r["system"] == reference]
        if not comp or not mine:
            continue
        ref = {m: [float(r[m]) for r in mine] for m in METRICS6}
        out.append({"claim": f"{reference} has the lowest mean F of the learners in {stage} ({world})", "stage": stage,
                    "world": world, "system": reference, "metric": "F", "kind": "best",
                    "held": _best_held(tables, stage, reference, base),
                    "data": {"reference": ref["F"], "others": [[float(r["F"]) for r in rs] for rs in comp.values()]}})
        for label, rs in comp.items():
            for m in METRICS6:
                out.append({"claim": f"{label} worse than {reference} on {m} in {stage} ({world}) at {CLAIM_LEVEL:g} %",
                            "stage": stage, "world": world, "system": label, "metric": m, "kind": "worse",
                            "held": _table6_held(tables, stage, label, m, reference),
                            "data": {"reference": ref[m], "other": [float(r[m]) for r in rs]}})
    return out


def _best_held(tables: Mapping[int, Mapping[str, Any]], stage: str, reference: str, base: set[str]) -> list[bool]:
    """Per replication that ran ``reference`` in ``stage``: whether its mean F is below every other learner's."""
    held = []
    for result in tables.values():
        st = next((s for s in result["stages"] if s["stage"] == stage), None)
        if st is None or reference not in st["systems"]:
            continue
        F = {lb: s["F"] for lb, s in st["systems"].items() if lb not in base}
        held.append(all(F[reference] < f for lb, f in F.items() if lb != reference))
    return held


def _table6_held(tables: Mapping[int, Mapping[str, Any]], stage: str, label: str, metric: str,
                 reference: str) -> list[bool]:
    """Per replication, whether its Table 6 row of ``label`` (or, pooled, its stage's one
    competitor) reaches :data:`CLAIM_LEVEL` on ``metric``."""
    held = []
    for result in tables.values():
        rows6 = [r for r in result["table6"] if r["stage"] == stage and not r["baseline"]
                 and r["reference"] == reference]
        row = next((r for r in rows6 if r["system"] == label), rows6[0] if len(rows6) == 1 else None)
        if row is not None and (row["system"] == label or label == BEST_OF_EARLIER):
            held.append(row[metric] is not None and row[metric] >= CLAIM_LEVEL)
    return held


def power(claim_list: Sequence[Mapping[str, Any]], *, seed: int, runs: Sequence[int] = POWER_RUNS,
          resamples: int = POWER_RESAMPLES, goal: float = POWER_GOAL) -> list[dict[str, Any]]:
    """Per claim: how often it held over the replications (the paper's design, with a Wilson
    interval), and the share of ``resamples`` draws of n runs per system from the pooled runs
    (with replacement) in which it holds, for each n of ``runs``; ``runs_needed`` the smallest
    n at which that share reaches ``goal`` (None: not within ``runs``)."""
    out = []
    for c in claim_list:
        rng = np.random.default_rng(ci_seed(seed, c["stage"], c["system"], f"power:{c['metric']}:{c['kind']}"))
        shares = {}
        d = c["data"]
        for n in runs:
            ref = _draw(d["reference"], n, rng, resamples)
            if c["kind"] == "best":
                ok = np.ones(resamples, bool)
                for other in d["others"]:
                    ok &= ref.mean(axis=1) < _draw(other, n, rng, resamples).mean(axis=1)
            else:
                ok = _welch_p(_draw(d["other"], n, rng, resamples), ref) <= 1.0 - CLAIM_LEVEL / 100.0
            shares[n] = float(ok.mean())
        k, K = sum(c["held"]), len(c["held"])
        ci = wilson_ci(k, K) if K else None
        out.append({key: c[key] for key in ("claim", "stage", "world", "system", "metric", "kind")}
                   | {"held": k, "replications": K, "held_pct": 100.0 * k / K if K else None,
                      "held_pct_ci": None if ci is None else [100.0 * ci[0], 100.0 * ci[1]],
                      "resampled_pct": {str(n): 100.0 * s for n, s in shares.items()},
                      "runs_needed": next((n for n in runs if shares[n] >= goal), None)})
    return out
