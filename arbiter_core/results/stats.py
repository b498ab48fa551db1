"""The paper's metrics (Section 4) and its Tables 5 and 6.

Per stage (each stage runs in one world; the paper's two stages are its worlds M1
and M2), over all the stage's runs:

* phi = mean T / mean sigma (Eq. 17); 0 when no run stalled (then phi * sigma = 0
  whatever phi is);
* per run F = (T + phi * sigma) / 2 (Eq. 16), lower is better; T of a run that
  did not finish is the time limit;
* a run is *good* when its F is below the stage's mean F, and *bad* when its F is
  among the worst 10 % of the stage's runs: the ceil(0.1 n) highest values of F,
  ties with the last of them included.

Table 5 gives, per stage and system, the means of T, sigma, F and the mu rate (%)
and the percentages of good and bad runs. Table 6 compares each system with the
reference (idiotypic) system of the same stage by a one-tailed Welch two-sample
t-test (``scipy.stats.ttest_ind(x, ref, equal_var=False, alternative="greater")``,
H1: the system's mean is greater, i.e. worse, than the reference's) for T, sigma
and F, reported as the significance level 100 * (1 - p), and the same level after
Holm's correction across the systems of the stage (one family per metric).

Uncertainty (:mod:`arbiter_core.results.intervals`): each mean of Table 5 (T, sigma, F,
mu) carries a seeded percentile bootstrap interval, each share (completed, good,
bad) a Wilson score interval, at ``confidence`` (default 95 %). The bootstrap seed
of a (stage, system, metric) is :func:`~arbiter_core.results.intervals.ci_seed` of the experiment
seed (:func:`~arbiter_core.results.intervals.mean_interval`, the rule every report follows).
"""
from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.experiments.metrics import CONFIDENCE, N_BOOT, fitness, phi_of
from arbiter_core.figures import RunFigure
from arbiter_core.results.declared import figure_samples, headings, union
from arbiter_core.results.intervals import ci_seed, holm, mean_interval, wilson_ci
from arbiter_core.results.stall_effect import stall_effect

#: How Table 6's test is done, for reports.
TTEST_VARIANT = ("one-tailed Welch two-sample t-test (unequal variances), "
                 "scipy.stats.ttest_ind(system, reference, equal_var=False, alternative='greater'); "
                 "level = 100 * (1 - p)")
HOLM_VARIANT = ("Holm step-down correction of the p-values across the systems of a stage, "
                "one family per metric (T, sigma, F); level = 100 * (1 - adjusted p)")
METRICS6 = ("T", "stalls", "F")
BAD_SHARE = 0.10
#: Table 5's means with a bootstrap interval and its shares with a Wilson interval.
MEAN_KEYS = ("T", "stalls", "F", "mu_pct")
SHARE_KEYS = ("good_pct", "bad_pct", "completed_pct")
#: Table 5's extra columns: the stall effect (:mod:`arbiter_core.results.stall_effect`) and the lock-ins.
TABLE5_EXTRA_KEYS = ("mu_stall_pct", "mu_free_pct", "stall_ratio", "stall_ratio_run", "lockins")


def bad_mask(F: np.ndarray, share: float = BAD_SHARE) -> np.ndarray:
    """The runs whose F is among the worst ``share`` of all: the ceil(share * n)
    largest values, ties with the last of them included."""
    F = np.asarray(F, float)
    if F.size == 0:
        return np.zeros(0, bool)
    k = max(1, math.ceil(share * F.size - 1e-9))
    threshold = np.sort(F)[-k]
    return F >= threshold


def _mean(values: Iterable[Any]) -> float | None:
    vals = [float(v) for v in values if v is not None]
    return float(np.mean(vals)) if vals else None


def _sd(values: Iterable[Any]) -> float | None:
    vals = [float(v) for v in values if v is not None]
    return float(np.std(vals, ddof=1)) if len(vals) > 1 else None


def _pct(x: float | None) -> float | None:
    return None if x is None else 100.0 * x


def _pair(ci: tuple[float, float] | None, scale: float = 1.0) -> list[float] | None:
    return None if ci is None else [scale * ci[0], scale * ci[1]]


def stage_metrics(records: Sequence[Mapping[str, Any]], order: Sequence[str] | None = None, *,
                  seed: int = 0, confidence: float = CONFIDENCE, n_boot: int = N_BOOT,
                  phi: float | None = None, intervals: bool = True,
                  baselines: Iterable[str] = (),
                  figures: Mapping[str, Sequence[RunFigure]] | None = None) -> dict[str, Any]:
    """phi, F per run, good/bad runs and the per-system means of one stage's records,
    each mean and share with its interval (``<key>_ci``: ``[low, high]`` or None);
    without ``intervals`` no ``_ci`` key (and no bootstrap) for callers that need the means only.

    ``phi`` (Eq. 17) defaults to the one of these records; a sweep pooling its cells
    passes the stage's phi over all cells instead, so that F compares across cells.
    The records are taken in run-id order, so the numbers do not depend on the order given.
    Runs of ``baselines`` (fixed policies, not competitors) are scored with the others'
    phi, mean F and bad threshold and do not enter them. ``figures`` (per label, what its
    arbiter declares) adds each figure's mean as ``<name>_pct``, None for the others' systems."""
    records = sorted(records, key=lambda r: str(r["run_id"]))
    every = union([figures or {}])
    T = np.array([float(r["T"]) for r in records])
    S = np.array([float(r["stalls"]) for r in records])
    pool = np.array([r["system"] not in set(baselines) for r in records], dtype=bool)
    if phi is None:
        phi = phi_of(T[pool], S[pool])
    F = fitness(T, S, phi)
    mean_F = float(F[pool].mean()) if pool.any() else float("nan")
    good = F < mean_F
    if pool.all():
        bad = bad_mask(F)
    else:
        bad = F >= float(F[pool][bad_mask(F[pool])].min()) if pool.any() else np.zeros(len(F), bool)
    labels = list(order) if order else []
    for r in records:
        if r["system"] not in labels:
            labels.append(r["system"])
    systems: dict[str, dict[str, Any]] = {}
    for label in labels:
        idx = [i for i, r in enumerate(records) if r["system"] == label]
        if not idx:
            continue
        rs = [records[i] for i in idx]
        systems[label] = {
            "n": len(idx),
            "T": float(T[idx].mean()), "stalls": float(S[idx].mean()), "F": float(F[idx].mean()),
            "T_sd": _sd(T[idx]), "stalls_sd": _sd(S[idx]), "F_sd": _sd(F[idx]),
            "mu_pct": _pct(_mean(r["mu_rate"] for r in rs)),
            "good_pct": 100.0 * float(good[idx].mean()), "bad_pct": 100.0 * float(bad[idx].mean()),
            "completed_pct": 100.0 * float(np.mean([bool(r["completed"]) for r in rs])),
            "mu_stall_pct": _pct(_mean(r.get("mu_rate_stall") for r in rs)),
            "mu_free_pct": _pct(_mean(r.get("mu_rate_free") for r in rs)),
            **{k: _mean(v) for k, v in figure_samples(rs, every, (figures or {}).get(label, ())).items()},
            "antibody_usage": np.sum([r.get("antibody_usage") or [] for r in rs], axis=0).tolist()
            if all(r.get("antibody_usage") for r in rs) else None,
            "statistics": arbiter_statistics(rs),
            **lockin_totals(rs),
        }
        stage = str(rs[0].get("stage"))
        systems[label].update(stall_effect(rs, intervals=intervals, confidence=confidence, n_boot=n_boot,
                                           seed=ci_seed(seed, stage, label, "stall_ratio")))
        if not intervals:
            continue
        means = {"T": T[idx], "stalls": S[idx], "F": F[idx], "mu_pct": [r["mu_rate"] for r in rs]}
        for key, values in means.items():
            systems[label][f"{key}_ci"] = _pair(mean_interval(
                values, seed, stage, label, key, confidence=confidence, n_boot=n_boot),
                100.0 if key == "mu_pct" else 1.0)
        systems[label].update({
            "good_pct_ci": _pair(wilson_ci(int(good[idx].sum()), len(idx), confidence=confidence), 100.0),
            "bad_pct_ci": _pair(wilson_ci(int(bad[idx].sum()), len(idx), confidence=confidence), 100.0),
            "completed_pct_ci": _pair(wilson_ci(sum(bool(r["completed"]) for r in rs), len(idx),
                                                confidence=confidence), 100.0),
        })
    return {
        "n_runs": len(records), "phi": phi, "mean_T": float(T.mean()) if T.size else None,
        "mean_stalls": float(S.mean()) if S.size else None, "mean_F": mean_F,
        "bad_threshold_F": float(F[bad].min()) if bad.any() else None,
        "systems": systems,
        "runs": [{"run_id": r["run_id"], "system": r["system"], "F": float(f), "good": bool(g), "bad": bool(b)}
                 for r, f, g, b in zip(records, F, good, bad)],
    }


def lockin_totals(records: Sequence[Mapping[str, Any]]) -> dict[str, int | None]:
    """``lockins`` and ``lockin_iterations`` summed over ``records`` (None unless every record has them)."""
    out: dict[str, int | None] = {}
    for key in ("lockins", "lockin_iterations"):
        values = [r.get(key) for r in records]
        out[key] = int(sum(values)) if values and all(v is not None for v in values) else None
    return out


def arbiter_statistics(records: Sequence[Mapping[str, Any]]) -> dict[str, float | None]:
    """The mean over ``records`` of each figure their arbiter's ``statistics()`` reported
    (the names each record lists under ``statistics``; runs where it is None skipped)."""
    names = dict.fromkeys(n for r in records for n in r.get("statistics") or ())
    return {n: _mean(r.get(n) for r in records) for n in names}


def welch_p(x: Sequence[float], ref: Sequence[float]) -> float | None:
    """p of the one-tailed Welch test that mean(x) > mean(ref); None when undefined
    (fewer than 2 values on a side, or both without variance and equal); 0 or 1 when
    both are without variance and differ."""
    from scipy import stats
    x, ref = np.asarray(x, float), np.asarray(ref, float)
    if x.size < 2 or ref.size < 2:
        return None
    def flat(a: np.ndarray) -> bool:  # no variance, up to float noise (e.g. runs stopped at the time limit)
        return float(np.ptp(a)) <= 1e-9 * max(1.0, float(np.abs(a).max()))

    if flat(x) and flat(ref):
        if abs(x.mean() - ref.mean()) <= 1e-9 * max(1.0, abs(float(ref.mean()))):
            return None
        return 0.0 if x.mean() > ref.mean() else 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        p = float(stats.ttest_ind(x, ref, equal_var=False, alternative="greater").pvalue)
    return None if math.isnan(p) else p


def _level(p: float | None) -> float | None:
    return None if p is None else 100.0 * (1.0 - p)


def significance(x: Sequence[float], ref: Sequence[float]) -> float | None:
    """100 * (1 - p) of :func:`welch_p`; None when undefined."""
    return _level(welch_p(x, ref))


def _column(runs: Sequence[Mapping[str, Any]], key: str, F_of: Mapping[str, float]) -> list[float]:
    """The runs' values of T or stalls, or their F (per run id)."""
    return [F_of[r["run_id"]] if key == "F" else r[key] for r in runs]


def analyse(records: Sequence[Mapping[str, Any]], *, stages: Sequence[tuple[str, str]] | None = None,
            reference: str | None = None, order: Sequence[str] | None = None, seed: int = 0,
            confidence: float = CONFIDENCE, n_boot: int = N_BOOT, baselines: Iterable[str] = (),
            figures: Mapping[str, Sequence[RunFigure]] | None = None) -> dict[str, Any]:
    """Metrics of every stage, and Tables 5 and 6 as lists of rows (``baselines``: systems
    marked ``baseline`` in both tables, out of phi, mean F and Table 6's Holm family;
    ``figures``: per label, the figures its arbiter declares, whose headings name them).

    ``stages`` is ``[(stage, world), ...]`` in order (default: as first seen in the
    records); ``reference`` the system Table 6 compares against (default: the
    first system of the first stage); ``order`` the preferred order of systems;
    ``seed``, ``confidence`` and ``n_boot`` set the intervals (see :func:`stage_metrics`).
    Records are taken in run-id order, whatever order they come in.
    """
    records = sorted(records, key=lambda r: str(r["run_id"]))
    if stages is None:
        seen: dict[str, str] = {}
        for r in records:
            seen.setdefault(r["stage"], r["world"])
        stages = list(seen.items())
    out_stages = []
    table5: list[dict[str, Any]] = []
    table6: list[dict[str, Any]] = []
    for stage, world in stages:
        rs = [r for r in records if r["stage"] == stage]
        if not rs:
            continue
        base = set(baselines)
        m = stage_metrics(rs, order, seed=seed, confidence=confidence, n_boot=n_boot, baselines=base, figures=figures)
        if reference is None:
            reference = next(iter(m["systems"]))
        m.update(stage=stage, world=world)
        out_stages.append(m)
        for label, s in m["systems"].items():
            row5 = {"stage": stage, "world": world, "system": label, "n": s["n"], "baseline": label in base}
            for key in (*MEAN_KEYS, *SHARE_KEYS):
                row5[key], row5[f"{key}_ci"] = s[key], s[f"{key}_ci"]
            row5["statistics"] = s["statistics"]
            for key in TABLE5_EXTRA_KEYS:
                row5[key] = s[key]
                if f"{key}_ci" in s:
                    row5[f"{key}_ci"] = s[f"{key}_ci"]
            table5.append(row5)
        if reference not in m["systems"]:
            continue
        F_of = {run["run_id"]: run["F"] for run in m["runs"]}
        ref_rs = [r for r in rs if r["system"] == reference]
        rows6: list[dict[str, Any]] = []
        pvalues: dict[str, list[float | None]] = {key: [] for key in METRICS6}
        for label in m["systems"]:
            if label == reference:
                continue
            sys_rs = [r for r in rs if r["system"] == label]
            row = {"stage": stage, "world": world, "system": label, "reference": reference,
                   "n": len(sys_rs), "n_reference": len(ref_rs), "baseline": label in base}
            for key in METRICS6:
                p = welch_p(_column(sys_rs, key, F_of), _column(ref_rs, key, F_of))
                row[key] = _level(p)
                if label in base:
                    row[f"{key}_holm"] = None
                else:
                    pvalues[key].append(p)
            rows6.append(row)
        for key in METRICS6:  # Holm across this stage's competitors, one family per metric
            for row, p in zip([r for r in rows6 if not r["baseline"]], holm(pvalues[key])):
                row[f"{key}_holm"] = _level(p)
        table6.extend(rows6)
    return {"reference": reference, "ttest": TTEST_VARIANT, "multiple_tests": HOLM_VARIANT,
            "figure_headings": headings(union([figures or {}])),
            "intervals": {"confidence": confidence, "means": "percentile bootstrap", "n_boot": n_boot,
                          "seed": "ci_seed(experiment seed, stage, system, metric)", "shares": "Wilson score"},
            "stages": out_stages, "table5": table5, "table6": table6}
