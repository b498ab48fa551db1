"""Lock-ins in ``arbiter analyze``: where an arbiter keeps choosing one failing antibody.

A lock-in (:mod:`arbiter_core.lockins`) is a stretch of at least
:data:`~arbiter_core.lockins.MIN_LENGTH` iterations of one antibody, each scoring
tau < 0, while another antibody had a nonzero match. Per group (world and system, and
cell in a sweep) :class:`LockinGroup` reports their number, the iterations spent in
them, the runs they happen in, the antibodies and dominant antigens they hold, and, for
arbiters with concentrations, the locked antibody's S1 (Eq. 6), S2, S3, Sg (Eqs. 7-9)
and concentration C against the best alternative's: the antibody other than the locked
one with the highest S1 (alpha, when the locked antibody is not alpha).

Sg is recomputed from the trace: P at each iteration replayed through Eq. 14, the
concentrations traced one iteration earlier (the arbiter's start values on the first),
the traced S1 and alpha, and the run's arbiter, which must offer
``global_match(paratope, idiotope, concentrations, S1, alpha)`` (the idiotypic arbiter
does); S1 and C are read from the trace as they are (float32).
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.experiments.sweep import format_value
from arbiter_core.lockins import MIN_LENGTH, lockin_stretches
from arbiter_core.results.reader import load_output
from arbiter_core.results.run_traces import run_traces

#: The per-antibody figures compared between the locked antibody and the best alternative.
TERMS = ("S1", "S2", "S3", "Sg", "C")
#: How many lock-ins a group lists one by one (the longest first).
LISTED = 5


def best_alternative(S1: np.ndarray, locked: int) -> int:
    """The antibody other than ``locked`` with the highest S1 (lowest index on ties)."""
    s = np.array(S1, dtype=float)
    s[locked] = -np.inf
    return int(np.argmax(s))


class LockinGroup:
    """Accumulates the lock-ins of one group's runs (:meth:`add` per run, then :meth:`result`)."""

    def __init__(self, min_length: int = MIN_LENGTH):
        self.min_length = min_length
        self.runs = self.iterations = 0
        self.found: list[dict[str, Any]] = []

    def add(self, run_id: str, tr: Mapping[str, np.ndarray], *, paratopes: Any = None,
            idiotope: np.ndarray | None = None, arbiter: Any = None,
            start_concentrations: np.ndarray | None = None) -> None:
        """One run's trace; ``paratopes`` (P at each iteration's start, iterations x N x L, or a
        function giving it, called only when the run has a lock-in), ``idiotope``, ``arbiter``
        and ``start_concentrations`` give Sg (see the module)."""
        chosen, tau, S1 = tr["chosen"].astype(int), tr["tau"].astype(float), tr["S1"].astype(float)
        self.runs += 1
        self.iterations += len(chosen)
        conc = tr.get("concentrations")
        match = getattr(arbiter, "global_match", None)
        found = lockin_stretches(chosen, tau, S1, self.min_length)
        if callable(paratopes):
            paratopes = paratopes() if found else None
        for st in found:
            span = slice(st.start, st.start + st.length)
            dominant = tr["dominant"][span].astype(int)
            item = {"run_id": run_id, "start": st.start, "length": st.length, "antibody": st.antibody,
                    "time": float(tr["time"][st.start]) if "time" in tr else None,
                    "antigen": int(np.bincount(dominant).argmax()),
                    "stalled_share": float(np.mean(tr["stalled"][span])) if "stalled" in tr else None,
                    "locked_is_alpha_share": float(np.mean(tr["alpha"][span] == st.antibody)),
                    "collided_share": float(np.mean(tr["collided"][span])) if "collided" in tr else None,
                    **_floor_shares(paratopes, span, st.antibody, dominant)}
            if conc is not None:
                item.update(self._network(st, tr, conc.astype(float), paratopes, idiotope, match,
                                          start_concentrations))
            self.found.append(item)

    def absorb(self, other: "LockinGroup") -> None:
        """Add ``other``'s runs and lock-ins to this group's (a pooled group)."""
        self.runs += other.runs
        self.iterations += other.iterations
        self.found += other.found

    @staticmethod
    def _network(st: Any, tr: Mapping[str, np.ndarray], conc: np.ndarray, paratopes: np.ndarray | None,
                 idiotope: np.ndarray | None, match: Any, start: np.ndarray | None) -> dict[str, Any]:
        """Mean S1, S2, S3, Sg and C of the locked antibody and of the best alternative."""
        S1, alpha = tr["S1"].astype(float), tr["alpha"].astype(int)
        sums = {who: dict.fromkeys(TERMS, 0.0) for who in ("locked", "alternative")}
        with_sg = match is not None and paratopes is not None and idiotope is not None and start is not None
        for t in range(st.start, st.start + st.length):
            alt = best_alternative(S1[t], st.antibody)
            terms = {"S1": S1[t], "C": conc[t]}
            if with_sg:
                before = conc[t - 1] if t > 0 else start
                terms.update(match(paratopes[t], idiotope, before, S1[t], int(alpha[t])))
            for who, i in (("locked", st.antibody), ("alternative", alt)):
                for k, v in terms.items():
                    sums[who][k] += float(v[i])
        return {who: {k: (v / st.length if k in ("S1", "C") or with_sg else None) for k, v in s.items()}
                for who, s in sums.items()}

    def result(self, antibodies: Sequence[str] = (), antigens: Sequence[str] = ()) -> dict[str, Any]:
        """The group's lock-ins: totals, by antibody and antigen, the network means, the longest."""
        total = sum(x["length"] for x in self.found)
        pairs: dict[tuple[int, int], list[int]] = {}
        for x in self.found:
            pairs.setdefault((x["antibody"], x["antigen"]), [0, 0])
            pairs[(x["antibody"], x["antigen"])][0] += 1
            pairs[(x["antibody"], x["antigen"])][1] += x["length"]
        by_pair = [{"antibody": a, "antibody_name": _name(antibodies, a), "antigen": g,
                    "antigen_name": _name(antigens, g), "count": c, "iterations": n}
                   for (a, g), (c, n) in sorted(pairs.items(), key=lambda kv: -kv[1][1])]
        network = None
        if self.found and "locked" in self.found[0]:
            network = {who: {k: _weighted(self.found, who, k) for k in TERMS} for who in ("locked", "alternative")}
        return {"min_length": self.min_length, "runs": self.runs, "count": len(self.found),
                "iterations": total, "share": total / self.iterations if self.iterations else None,
                "runs_with": len({x["run_id"] for x in self.found}),
                "stalled_share": _weighted_share(self.found, "stalled_share"),
                "collided_share": _weighted_share(self.found, "collided_share"),
                "locked_is_alpha_share": _weighted_share(self.found, "locked_is_alpha_share"),
                "floor_share": _weighted_share(self.found, "floor_share"),
                "column_floor_share": _weighted_share(self.found, "column_floor_share"),
                "by_antibody_antigen": by_pair, "network": network,
                "longest": sorted(self.found, key=lambda x: -x["length"])[:LISTED]}


def _floor_shares(paratopes: np.ndarray | None, span: slice, locked: int, dominant: np.ndarray) -> dict[str, Any]:
    """The shares of a lock-in's iterations in which the locked antibody's score for the
    dominant antigen, P[locked, d], is at Eq. 14's floor 0 (``floor_share``: a failure
    cannot lower it), and in which every antibody's is (``column_floor_share``: S1 then
    comes from the other presenting antigens alone, Eq. 3); None without the paratopes."""
    if paratopes is None:
        return {"floor_share": None, "column_floor_share": None}
    column = paratopes[np.arange(span.start, span.stop), :, dominant]        # P[t, :, d_t]
    return {"floor_share": float(np.mean(column[:, locked] == 0)),
            "column_floor_share": float(np.mean(column.max(axis=1) == 0))}


def _name(names: Sequence[str], i: int) -> str:
    return names[i] if 0 <= i < len(names) else str(i)


def _weighted(found: Sequence[Mapping[str, Any]], who: str, key: str) -> float | None:
    """The mean of ``key`` over every iteration of the lock-ins (each lock-in weighs its length)."""
    vals = [(x[who][key], x["length"]) for x in found if x.get(who) and x[who][key] is not None]
    n = sum(w for _, w in vals)
    return sum(v * w for v, w in vals) / n if n else None


def _weighted_share(found: Sequence[Mapping[str, Any]], key: str) -> float | None:
    vals = [(x[key], x["length"]) for x in found if x.get(key) is not None]
    n = sum(w for _, w in vals)
    return sum(v * w for v, w in vals) / n if n else None


def lockin_markdown(g: Mapping[str, Any]) -> list[str]:
    """analysis.md's lock-in paragraph of one group, in words."""
    lk = g.get("lockins")
    if lk is None:
        return []
    head = (f"**Lock-ins** (at least {lk['min_length']} consecutive iterations of one antibody, each scoring "
            f"tau < 0, while another antibody matched).")
    if not lk["count"]:
        return [f"{head} None in {lk['runs']} runs.", ""]
    pairs = "; ".join(f"{p['antibody_name']} with {p['antigen_name']} dominant: {p['count']} "
                      f"({p['iterations']} iterations)" for p in lk["by_antibody_antigen"][:4])
    text = (f"{head} {lk['count']} in {lk['runs_with']} of {lk['runs']} runs, {lk['iterations']} iterations "
            f"({100 * lk['share']:.1f}% of the group's); {_pct(lk['stalled_share'])} of them stalled, "
            f"{_pct(lk['collided_share'])} collisions; the locked antibody was alpha in "
            f"{_pct(lk['locked_is_alpha_share'])}; its score for the dominant antigen was at 0 (Eq. 14's floor) in "
            f"{_pct(lk.get('floor_share'))}, every antibody's in {_pct(lk.get('column_floor_share'))}. By antibody and dominant antigen: {pairs}.")
    net = lk.get("network")
    if net:
        lo, al = net["locked"], net["alternative"]
        text += (f" Locked antibody against the best alternative by S1 (means over the lock-in iterations): "
                 f"S1 {_num(lo['S1'])} vs {_num(al['S1'])}, C {_num(lo['C'])} vs {_num(al['C'])}")
        if lo["Sg"] is not None:
            text += (f", Sg {_num(lo['Sg'])} vs {_num(al['Sg'])} (of which S3 {_num(lo['S3'])} vs {_num(al['S3'])}"
                     f" and S2 {_num(lo['S2'])} vs {_num(al['S2'])})")
        text += "."
    longest = lk["longest"][0]
    text += (f" Longest: {longest['length']} iterations of antibody {longest['antibody']} from iteration "
             f"{longest['start']} of {longest['run_id']}.")
    return [text, ""]


def _share(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.0f}"


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.0f}%"


def _num(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.2f}"


def lockins_of(out_dir: str | os.PathLike, *, registry: Any = None) -> dict[str, Any]:
    """The lock-ins alone of every group (world, system, cell) of ``out_dir``: what
    ``arbiter analyze --lockins-only`` writes (much faster than the whole analysis). In a
    sweep's directory also ``by_axis``: the groups pooled per value of each axis (every cell
    with that value, per world and system)."""
    meta = load_output(out_dir)[0]
    groups: dict[tuple[str, str, str], LockinGroup] = {}
    pooled: dict[tuple[str, str, str, str], LockinGroup] = {}
    order: dict[str, int] = {}
    for run in run_traces(out_dir, registry=registry):
        rec = run.record
        order.setdefault(run.cell, run.cell_index)
        one = LockinGroup()
        run.add_lockins(one)
        groups.setdefault((run.cell, rec["world"], rec["system"]), LockinGroup()).absorb(one)
        if run.cell:
            for axis, value in (rec.get("cell") or {}).items():
                pooled.setdefault((axis, format_value(value), rec["world"], rec["system"]), LockinGroup()).absorb(one)
    names = (meta.get("antibodies", []), meta.get("antigens", []))
    out = {"source": str(out_dir), "experiment": meta.get("name"),
           "groups": [{**({"cell": k[0]} if k[0] else {}), "world": k[1], "system": k[2], "lockins": g.result(*names)}
                      for k, g in sorted(groups.items(), key=lambda kv: (order.get(kv[0][0], 0), kv[0]))]}
    if pooled:
        first = {k: i for i, k in enumerate(pooled)}                 # axes and values in the order met
        axis_order = {a: min(i for k, i in first.items() if k[0] == a) for a, *_ in pooled}
        value_order = {k[:2]: min(i for q, i in first.items() if q[:2] == k[:2]) for k in pooled}
        out["by_axis"] = [{"axis": k[0], "value": k[1], "world": k[2], "system": k[3], "lockins": g.result(*names)}
                          for k, g in sorted(pooled.items(),
                                             key=lambda kv: (axis_order[kv[0][0]], value_order[kv[0][:2]], kv[0][2:]))]
    return out


def by_axis_markdown(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """lockins.md's table of the lock-ins pooled per axis value: how many, how much of the
    time, whether the locked antibody was alpha, and its S1, C and Sg against the best
    alternative's (means over the lock-in iterations)."""
    lines = ["## By axis value", "",
             "Every cell with the axis value pooled, per world and system. Locked / alternative: the "
             "locked antibody's mean against the best alternative's (the antibody of highest S1 besides "
             "it) over the lock-in iterations.", "",
             "| Axis | Value | World | System | Runs | Lock-ins | Runs with one | Iterations in them (%) | "
             "Locked is alpha (%) | Its P[d] at 0 (%) | S1 locked / alt. | C locked / alt. | Sg locked / alt. | "
             "S2, S3 locked |",
             "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lk = r["lockins"]
        net = lk.get("network") or {}
        lo, al = net.get("locked") or {}, net.get("alternative") or {}
        pair = (lambda k: f"{_num(lo.get(k))} / {_num(al.get(k))}" if lo else "n/a")
        share = "n/a" if lk["share"] is None else f"{100 * lk['share']:.1f}"
        alpha, floor = (_share(lk.get(k)) for k in ("locked_is_alpha_share", "floor_share"))
        terms = f"{_num(lo.get('S2'))}, {_num(lo.get('S3'))}" if lo else "n/a"
        lines.append(f"| {r['axis']} | {r['value']} | {r['world']} | {r['system']} | {lk['runs']} | {lk['count']} | "
                     f"{lk['runs_with']} | {share} | {alpha} | {floor} | {pair('S1')} | {pair('C')} | {pair('Sg')} | "
                     f"{terms} |")
    return [*lines, ""]


def lockins_report(result: Mapping[str, Any]) -> str:
    """lockins.md: a line per group with lock-ins and without, then each group's paragraph."""
    lines = [f"# Lock-ins in {result.get('experiment') or result['source']}", "",
             "| Cell | World | System | Runs | Lock-ins | Runs with one | Iterations in them (%) |",
             "|---|---|---|---:|---:|---:|---:|"]
    for g in result["groups"]:
        lk = g["lockins"]
        share = "n/a" if lk["share"] is None else f"{100 * lk['share']:.1f}"
        lines.append(f"| {g.get('cell', '')} | {g['world']} | {g['system']} | {lk['runs']} | {lk['count']} | "
                     f"{lk['runs_with']} | {share} |")
    lines.append("")
    if result.get("by_axis"):
        lines += by_axis_markdown(result["by_axis"])
    for g in result["groups"]:
        lines += [f"## {g['system']} in {g['world']}" + (f", cell {g['cell']}" if g.get("cell") else ""), "",
                  *lockin_markdown(g)]
    return "\n".join(lines) + "\n"
