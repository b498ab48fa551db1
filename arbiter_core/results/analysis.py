"""``arbiter analyze DIR``: how the alternatives an arbiter chooses rank, succeed,
resemble alpha and relate to past use (the paper's Section 6, items 1-4).

Reads a results directory written with traces (``experiment.json``, ``runs.jsonl``,
``traces/*.npz`` carrying S1 and the initial paratope) into one group per world and
system (and cell, in a sweep's directory: each run is read with its cell's
configuration, :func:`arbiter_core.experiments.output.run_config`); :func:`analysis_of`
gives the groups and :func:`markdown` the summary. Writing ``analysis.json``,
``analysis.md`` and the plots is :func:`arbiter_core.views.analysis.analyze`.

- ``difference_rates``: the share of iterations with chosen != alpha, stall / free;
- ``rank_histogram``: the chosen antibody's rank by S1 (Eq. 6; alpha is rank 1) when
  it is not alpha, stall / free;
- ``success_rate``: the share of iterations with tau > 0 for alpha and for
  alternative choices, stall / free;
- ``similarity``: the distance of the chosen alternative to alpha against a
  uniformly random other antibody, by action (Table 2), idiotope row (Table 3) and
  paratope row at that moment (P replayed through Eq. 14);
- ``memory``: concentration against iterations since the antibody last ran;
- ``choice_fit``: the maximum-likelihood (grid) parameters of the memory arbiter's
  choice rule, exp((w z(S1) + (1 - w) s z(m)) / T - similar d / mean(d)), for the
  alternatives this system chose, m its use-memory replayed with decay
  :data:`FIT_DECAY` and d the idiotope row distance to alpha.
"""
from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.results.intervals import wilson_ci
from arbiter_core.results.learning import LearningGroup, learning_markdown, world_map_of
from arbiter_core.results.lockins import LockinGroup, lockin_markdown
from arbiter_core.results.reader import load_output
from arbiter_core.results.run_traces import replay_paratope, run_traces
from arbiter_core.registry import get_registry

SPLITS = ("stall", "free")
MEASURES = ("action", "idiotope", "paratope")
#: Upper edges (exclusive) of the memory bins of iterations since last run: 1, 2, 3-4, 5-8, ...
MEMORY_EDGES = (2, 3, 5, 9, 17, 33, 65, 129, 257, 513, 1025)
#: The grid of the choice fit: w, temperature, memory sign (+1 prefer recent use) and similar.
FIT_W = tuple(round(0.1 * k, 1) for k in range(11))
FIT_T = (0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0)
FIT_SIGN = (1, -1)
FIT_SIMILAR = (0.0, 0.25, 0.5, 1.0, 2.0)
#: Decay per iteration of the use-memory replayed for the fit: I_D's death rate k2 (Eq. 11).
FIT_DECAY = 0.05
#: Largest difference tolerated between the replayed and the traced final paratope.
REPLAY_TOLERANCE = 1e-4


# -- the four items, on one trace (pure functions, tested on hand-built traces) ------------------

def alternative_rank(S1: np.ndarray, alpha: int, chosen: int) -> int:
    """Rank of ``chosen`` by S1 when alpha holds rank 1: 2 + the antibodies other than
    alpha ahead of it (higher S1, or equal S1 and a lower index, as
    :func:`arbiter_core.immune.ranked` orders them)."""
    s = S1[chosen]
    ahead = (S1 > s) | ((S1 == s) & (np.arange(len(S1)) < chosen))
    ahead[alpha] = False
    return 2 + int(ahead.sum())


def iterations_since_run(chosen: np.ndarray, n: int) -> np.ndarray:
    """For every iteration t and antibody i, t minus the last iteration before t in
    which i ran (0 where it has not run yet)."""
    last = np.full(n, -1)
    out = np.zeros((len(chosen), n), dtype=np.int64)
    for t, c in enumerate(chosen.tolist()):
        out[t] = np.where(last >= 0, t - last, 0)
        last[c] = t
    return out


def choice_fit(zS: np.ndarray, zM: np.ndarray, D: np.ndarray, y: np.ndarray,
               logits: Any) -> dict[str, Any] | None:
    """Grid maximum likelihood of the choice rule ``logits`` (the memory arbiter's
    ``choice_logits``) on K alternatives: zS, zM, D are K x (N-1) (standardised S1,
    standardised use-memory, idiotope distance over its mean) and y the index of the chosen
    one among them; returns the best parameters and mean log-likelihoods."""
    if not len(y):
        return None
    rows = np.arange(len(y))

    def loglik(w: float, T: float, sign: int, sim: float) -> float:
        L = logits(zS, zM, D, 1.0, w=w, temperature=T, recency_sign=sign, similar=sim)
        L -= L.max(axis=1, keepdims=True)
        return float((L[rows, y] - np.log(np.exp(L).sum(axis=1))).mean())

    grid = [(loglik(w, T, sg, sm), w, T, sg, sm) for w in FIT_W for T in FIT_T for sg in FIT_SIGN
            for sm in FIT_SIMILAR]
    ll, w, T, sign, sim = max(grid, key=lambda r: r[0])
    return {"n": int(len(y)), "w": w, "temperature": T, "recency": "prefer" if sign > 0 else "avoid",
            "similar": sim, "loglik": ll, "loglik_uniform": float(-np.log(zS.shape[1])),
            "loglik_without_similar": max(r[0] for r in grid if r[4] == 0.0),
            "decay": FIT_DECAY}


def _distances(rows: np.ndarray, alpha: int, chosen: int) -> tuple[float, float]:
    """(distance chosen-alpha, mean distance of the other antibodies to alpha)."""
    d = np.linalg.norm(rows - rows[alpha], axis=1)
    others = np.delete(d, alpha)
    return float(d[chosen]), float(others.mean())


class _Group:
    """Accumulates the items over the runs of one world and system."""

    def __init__(self, world: str, system: str, arbiter: str, n: int, cell: str | None = None):
        self.world, self.system, self.arbiter, self.n, self.cell = world, system, arbiter, n, cell
        self.runs = self.iterations = 0
        self.counts = {s: [0, 0] for s in SPLITS}                         # [iterations, differing]
        self.ranks = {s: np.zeros(n + 2, dtype=np.int64) for s in SPLITS}
        self.success = {s: {k: [0, 0] for k in ("alpha", "alternative")} for s in SPLITS}
        self.dist = {m: [[], []] for m in MEASURES}                       # [chosen], [baseline]
        self.mem_sum = np.zeros(len(MEMORY_EDGES) + 1)
        self.mem_n = np.zeros(len(MEMORY_EDGES) + 1, dtype=np.int64)
        self.mem_gap: list[np.ndarray] = []
        self.mem_conc: list[np.ndarray] = []
        self.replay_error = 0.0
        self.fit: list[list[np.ndarray]] = [[], [], [], []]                 # zS, zM, D, y
        registry = get_registry()                # the rule to fit: the memory arbiter's own
        self.rule = registry.get("arbiter", "memory") if "memory" in registry.names("arbiter") else None

    def add(self, tr: Mapping[str, np.ndarray], actions: np.ndarray | None, idiotope: np.ndarray,
            p_max: float) -> None:
        alpha, chosen = tr["alpha"].astype(int), tr["chosen"].astype(int)
        stalled, tau, S1 = tr["stalled"].astype(bool), tr["tau"].astype(float), tr["S1"].astype(float)
        self.runs += 1
        self.iterations += len(chosen)
        P = None
        if "initial_paratope" in tr:
            P = replay_paratope(tr["initial_paratope"], chosen, tr["dominant"].astype(int), tau, p_max)
            if len(chosen):
                final = np.array(P[-1])
                c, d = chosen[-1], int(tr["dominant"][-1])
                final[c, d] = min(p_max, max(0.0, final[c, d] + tau[-1]))
                err = float(np.abs(final - tr["final_paratope"]).max())
                self.replay_error = max(self.replay_error, err)
        use = np.zeros(self.n)                                            # use-memory, for the fit
        for t in range(len(chosen)):
            split = "stall" if stalled[t] else "free"
            differs = chosen[t] != alpha[t]
            self.counts[split][0] += 1
            kind = "alternative" if differs else "alpha"
            self.success[split][kind][0] += 1
            self.success[split][kind][1] += bool(tau[t] > 0)
            if not differs:
                use *= 1.0 - FIT_DECAY
                use[chosen[t]] += 1.0
                continue
            if self.rule is not None:                      # the memory arbiter's features of the others
                zS, zM, d = self.rule.choice_features(S1[t], use, idiotope, alpha[t])
                scale = d.mean()
                among = chosen[t] - (chosen[t] > alpha[t])   # its index among the others
                for store, value in zip(self.fit, (zS, zM, d / scale if scale > 0 else d, np.array([among]))):
                    store.append(value)
            use *= 1.0 - FIT_DECAY
            use[chosen[t]] += 1.0
            self.counts[split][1] += 1
            self.ranks[split][alternative_rank(S1[t], alpha[t], chosen[t])] += 1
            rows = {"action": actions, "idiotope": idiotope, "paratope": None if P is None else P[t]}
            for m in MEASURES:
                if rows[m] is not None:
                    dc, db = _distances(rows[m], alpha[t], chosen[t])
                    self.dist[m][0].append(dc)
                    self.dist[m][1].append(db)
        if "concentrations" in tr and len(chosen):
            gap = iterations_since_run(chosen, self.n)
            conc = tr["concentrations"].astype(float)
            ran = gap > 0
            bins = np.searchsorted(MEMORY_EDGES, gap[ran], side="right")
            np.add.at(self.mem_sum, bins, conc[ran])
            np.add.at(self.mem_n, bins, 1)
            self.mem_gap.append(gap[ran])
            self.mem_conc.append(conc[ran])

    def result(self) -> dict[str, Any]:
        rates = {s: {"iterations": c[0], "differing": c[1], "rate": c[1] / c[0] if c[0] else None}
                 for s, c in self.counts.items()}
        total, diff = sum(c[0] for c in self.counts.values()), sum(c[1] for c in self.counts.values())
        rates["all"] = {"iterations": total, "differing": diff, "rate": diff / total if total else None}
        ranks = {s: {str(r): int(v) for r, v in enumerate(h) if v} for s, h in self.ranks.items()}
        success = {s: {k: {"iterations": v[0], "successes": v[1], "rate": v[1] / v[0] if v[0] else None,
                           "interval": _interval(v[1], v[0])}
                       for k, v in kinds.items()} for s, kinds in self.success.items()}
        similarity: dict[str, Any] = {}
        for m in MEASURES:
            dc, db = (np.array(x) for x in self.dist[m])
            if not len(dc):
                similarity[m] = None
                continue
            mc, mb = float(dc.mean()), float(db.mean())
            similarity[m] = {"n": int(len(dc)), "chosen_distance": mc, "baseline_distance": mb,
                             "ratio": mc / mb if mb > 0 else None,
                             "closer_share": float(np.mean(dc < db))}
        told = {m: abs(math.log(v["ratio"])) for m, v in similarity.items()
                if v and v["ratio"] and v["ratio"] > 0}
        memory = None
        if self.mem_n.sum():
            lows = (1,) + MEMORY_EDGES
            bins = [{"from": lo, "to": (hi - 1 if hi else None), "n": int(n),
                     "mean_concentration": float(s / n)}
                    for lo, hi, n, s in zip(lows, MEMORY_EDGES + (None,), self.mem_n, self.mem_sum) if n]
            memory = {"bins": bins, "spearman": _spearman(np.concatenate(self.mem_gap),
                                                          np.concatenate(self.mem_conc))}
        cell = {} if self.cell is None else {"cell": self.cell}
        return {**cell, "world": self.world, "system": self.system, "arbiter": self.arbiter, "runs": self.runs,
                "iterations": self.iterations, "difference_rates": rates, "rank_histogram": ranks,
                "success_rate": success, "similarity": similarity,
                "most_telling_similarity": max(told, key=told.get) if told else None,
                "memory": memory, "choice_fit": self._choice_fit(),
                "paratope_replay_max_error": self.replay_error}

    def _choice_fit(self) -> dict[str, Any] | None:
        if not self.fit[3]:
            return None
        zS, zM, D = (np.array(x) for x in self.fit[:3])
        return choice_fit(zS, zM, D, np.concatenate(self.fit[3]), self.rule.choice_logits)


def _interval(k: int, n: int) -> list[float] | None:
    """The Wilson 95 % interval of a proportion k / n, as a list (JSON)."""
    ci = wilson_ci(k, n)
    return None if ci is None else list(ci)


def _spearman(x: np.ndarray, y: np.ndarray) -> float | None:
    from scipy.stats import spearmanr
    if len(x) < 3 or np.all(x == x[0]) or np.all(y == y[0]):
        return None
    return float(spearmanr(x, y).statistic)


# -- the results directory -------------------------------------------------------------------

def analysis_of(out_dir: str | os.PathLike, *, registry: Any = None) -> dict[str, Any]:
    """The analysis of the traces in ``out_dir`` (what analysis.json holds).

    One group per world and system, and per cell in a sweep's directory (:func:`run_traces`:
    each run read with its own configuration; a replications directory pooled over its
    replications). Each group also has its ``lockins`` (:mod:`arbiter_core.results.lockins`)."""
    meta = load_output(out_dir)[0]
    groups: dict[tuple[str, str, str], _Group] = {}
    learning: dict[tuple[str, str, str], LearningGroup] = {}
    lockins: dict[tuple[str, str, str], LockinGroup] = {}
    order: dict[str, int] = {}
    for run in run_traces(out_dir, registry=registry):
        rec, tr, cs = run.record, run.trace, run.settings
        n = tr["S1"].shape[1]
        key = (run.cell, rec["world"], rec["system"])
        order.setdefault(run.cell, run.cell_index)
        if key not in groups:
            groups[key] = _Group(rec["world"], rec["system"], rec.get("arbiter", rec["system"]), n, run.cell or None)
            learning[key] = LearningGroup(n, tr["final_paratope"].shape[1], cs.p_max,
                                          world_map_of(cs.registry, cs.config, rec.get("stage"), rec["world"]))
            lockins[key] = LockinGroup()
        groups[key].add(tr, cs.actions, run.idiotope, cs.p_max)
        learning[key].add(tr, float(rec["T"]), int(rec.get("doors_crossed", 0)))
        run.add_lockins(lockins[key])
    names = (meta.get("antibodies", []), meta.get("antigens", []))
    return {"source": str(out_dir), "experiment": meta.get("name"),
            "antibodies": meta.get("antibodies", []), "antigens": meta.get("antigens", []),
            "groups": [{**g.result(), **learning[k].result(), "lockins": lockins[k].result(*names)}
                       for k, g in sorted(groups.items(), key=lambda kv: (order.get(kv[0][0], 0), kv[0]))]}


# -- the summary -------------------------------------------------------------------------------

def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f}%"


def markdown(result: Mapping[str, Any], images: Sequence[Sequence[str]] = ()) -> str:
    """analysis.md: per world and system, one paragraph per item saying what the data show;
    ``images`` holds each group's plots (paths relative to the results directory), in order."""
    lines = [f"# Analysis of {result.get('experiment') or result['source']}", ""]
    for k, g in enumerate(result["groups"]):
        lines += [f"## {group_title(g)} ({g['runs']} runs, {g['iterations']} iterations)", ""]
        if g["paratope_replay_max_error"] > REPLAY_TOLERANCE:
            lines += [f"**Warning.** The paratope replayed through Eq. 14 ends up to "
                      f"{g['paratope_replay_max_error']:.3g} from the traced final paratope (tolerance "
                      f"{REPLAY_TOLERANCE:g}): the paratope distances below do not follow these runs.", ""]
        r = g["difference_rates"]
        lines += [f"**Difference rates.** The chosen antibody differs from alpha in {_pct(r['stall']['rate'])} "
                  f"of stall iterations ({r['stall']['differing']} of {r['stall']['iterations']}) and "
                  f"{_pct(r['free']['rate'])} of free ones ({r['free']['differing']} of "
                  f"{r['free']['iterations']}); {_pct(r['all']['rate'])} overall.", ""]
        lines += lockin_markdown(g)
        parts = []
        for s in SPLITS:
            h = g["rank_histogram"][s]
            total = sum(h.values())
            if not total:
                parts.append(f"no {s} alternatives")
                continue
            top = sorted(h.items(), key=lambda kv: -kv[1])[:3]
            mean = sum(int(k) * v for k, v in h.items()) / total
            parts.append(f"{s}: {total} alternatives, mean rank {mean:.1f}, most often rank "
                         + ", ".join(f"{k} ({100 * v / total:.0f}%)" for k, v in top))
        lines += ["**Rank of alternatives by S1** (alpha is rank 1). " + "; ".join(parts) + ".", ""]
        sr = g["success_rate"]
        parts = [f"{s}: alpha {_pct(sr[s]['alpha']['rate'])} (n={sr[s]['alpha']['iterations']}), "
                 f"alternatives {_pct(sr[s]['alternative']['rate'])} (n={sr[s]['alternative']['iterations']})"
                 for s in SPLITS]
        verdict = _success_verdict(sr)
        lines += ["**Success (tau > 0).** " + "; ".join(parts) + f". {verdict}", ""]
        parts = []
        for m in MEASURES:
            v = g["similarity"][m]
            if v is None:
                parts.append(f"{m}: not available")
            else:
                parts.append(f"{m}: chosen {v['chosen_distance']:.3f} vs random other {v['baseline_distance']:.3f} "
                             f"(ratio {v['ratio']:.2f}, closer than the baseline in {_pct(v['closer_share'])})"
                             if v["ratio"] is not None else f"{m}: baseline distance 0")
        told = g["most_telling_similarity"]
        lines += ["**Similarity to alpha** (distance; lower is more similar). " + "; ".join(parts)
                  + (f". The measure that separates chosen alternatives from random ones most is {told}."
                     if told else "."), ""]
        mem = g["memory"]
        if mem is None:
            lines += ["**Memory.** This system keeps no concentrations.", ""]
        else:
            b = mem["bins"]
            rho = mem["spearman"]
            trend = ("falls" if rho < 0 else "rises") if rho is not None else "does not change"
            lines += [f"**Memory.** Concentration {trend} with the iterations since an antibody last ran "
                      f"(Spearman {rho if rho is None else f'{rho:+.2f}'}): mean "
                      + ", ".join(f"{x['mean_concentration']:.2f} at {x['from']}"
                                  f"{'' if x['to'] == x['from'] else '-' + (str(x['to']) if x['to'] else '')}"
                                  f" (n={x['n']})" for x in b) + ".", ""]
        fit = g.get("choice_fit")
        if fit:
            lines += [f"**Choice fit.** The memory arbiter's rule fits these {fit['n']} alternatives best with "
                      f"w = {fit['w']:g}, temperature {fit['temperature']:g}, recent use a reason to "
                      f"{fit['recency']} and similar = {fit['similar']:g} (mean log-likelihood "
                      f"{fit['loglik']:.3f}; {fit['loglik_without_similar']:.3f} with similar = 0; "
                      f"{fit['loglik_uniform']:.3f} for a uniform draw).", ""]
        if "learned_policy" in g:
            lines += learning_markdown(g, result.get("antigens", []), result.get("antibodies", []))
        lines += [f"![{Path(p).stem}]({p})" for p in (images[k] if k < len(images) else ())] + [""]
    return "\n".join(lines)


def _success_verdict(sr: Mapping[str, Any]) -> str:
    a, b = sr["stall"]["alternative"], sr["stall"]["alpha"]
    if a["interval"] is None or b["interval"] is None:
        return "Too few stall choices of one kind to compare."
    if a["interval"][0] > b["interval"][1]:
        return "In stalls, alternatives succeed more often than alpha (95% intervals apart)."
    if a["interval"][1] < b["interval"][0]:
        return "In stalls, alternatives succeed less often than alpha (95% intervals apart)."
    return "In stalls, the 95% intervals of alternatives and alpha overlap."


# -- naming a group ---------------------------------------------------------------------------

def group_slug(g: Mapping[str, Any]) -> str:
    """``<world>_<system>[_<cell>]`` with every character outside ``[A-Za-z0-9_.-]`` as ``-`` (file names)."""
    name = f"{g['world']}_{g['system']}" + (f"_{g['cell']}" if g.get("cell") else "")
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", name)


def group_title(g: Mapping[str, Any]) -> str:
    """``I_D in M1`` (``, cell b=80`` in a sweep)."""
    return f"{g['system']} in {g['world']}" + (f", cell {g['cell']}" if g.get("cell") else "")
