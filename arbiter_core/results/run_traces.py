"""The runs of a results directory with their traces, for the per-group diagnostics.

:func:`run_traces` reads ``experiment.json``, ``runs.jsonl`` and each run's trace and yields
one :class:`RunTrace` per run with a trace: its record, its trace, its cell (a sweep's cell
id, ``""`` outside a sweep and in a replications directory, whose replications pool) and
what the runs of its cell share (:class:`CellSettings`: the configuration, the registry of
its plugins, the antibodies' actions, p_max, the idiotope and the systems' arbiters).
``arbiter analyze`` (:mod:`arbiter_core.results.analysis`) and the lock-ins
(:mod:`arbiter_core.results.lockins`) build on it. :func:`replay_paratope` gives P at every
iteration from the trace (Eq. 14 replayed).
"""
from __future__ import annotations

import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments.output import RUNS_FILE, run_cell, run_config
from arbiter_core.network import TABLE3_IDIOTOPE
from arbiter_core.results.reader import load_output


def replay_paratope(initial: np.ndarray, chosen: np.ndarray, dominant: np.ndarray, tau: np.ndarray,
                    p_max: float = 1.0) -> np.ndarray:
    """P at the start of every iteration (iterations x N x L), replayed from the initial
    paratope through Eq. 14: P[chosen, d] <- min(p_max, max(0, P[chosen, d] + tau))."""
    P = np.array(initial, dtype=float)
    out = np.empty((len(chosen),) + P.shape)
    for t, (c, d, r) in enumerate(zip(chosen.tolist(), dominant.tolist(), tau.tolist())):
        out[t] = P
        P[c, d] = min(p_max, max(0.0, P[c, d] + r))
    return out


def action_rows(meta: Mapping[str, Any], config: Mapping[str, Any], registry: Any) -> np.ndarray | None:
    """Antibodies' Table 2 speeds (angular, linear), each axis scaled by its range
    over the antibodies; a variable angular speed counts as 0 (its turn law is symmetric)."""
    comps = config.get("components") or {}
    rows = []
    for name in meta.get("antibodies", []):
        try:
            ab = registry.create("antibody", name, **dict(comps.get(name, {})))
        except ArbiterInputError:
            return None
        rows.append(ab.nominal_action())
    if not rows or all(a is None and v is None for a, v in rows):
        return None
    arr = np.array([[0.0 if a is None else a, 0.0 if v is None else v] for a, v in rows], dtype=float)
    span = arr.max(axis=0) - arr.min(axis=0)
    span[span == 0] = 1.0
    return arr / span


def idiotope_of(meta: Mapping[str, Any], config: Mapping[str, Any], shape: tuple[int, int]) -> np.ndarray:
    """The idiotope the runs used: the configuration's file, else Table 3 (zeros for another shape)."""
    from arbiter_core.experiments.paratopes import read_matrix
    spec = config.get("idiotope")
    if spec:
        path = Path(spec["source"])
        if not path.is_absolute() and meta.get("config_file"):
            path = Path(meta["config_file"]).parent / path
        return read_matrix(path)
    return TABLE3_IDIOTOPE if shape == TABLE3_IDIOTOPE.shape else np.zeros(shape)


class CellSettings:
    """What the runs of one cell (or of a whole experiment) share: their configuration, the
    registry of its plugins, the antibodies' actions, p_max, the idiotope and the arbiters."""

    def __init__(self, meta: Mapping[str, Any], config: Mapping[str, Any], registry: Any,
                 registries: dict[tuple[str, ...], Any]):
        from arbiter_core.experiments.components import experiment_registry
        self.meta, self.config = meta, config
        plugins = tuple(config.get("plugins") or ())
        if registry is None and plugins not in registries:
            registries[plugins] = experiment_registry(plugins)
        self.registry = registry or registries[plugins]
        self.actions = action_rows(meta, config, self.registry)
        self.p_max = float(config.get("p_max", 1.0))
        self._idiotope: np.ndarray | None = None
        self._arbiters: dict[str, Any] = {}

    def idiotope(self, shape: tuple[int, int]) -> np.ndarray:
        """The runs' idiotope (:func:`idiotope_of`), read once."""
        if self._idiotope is None:
            self._idiotope = idiotope_of(self.meta, self.config, shape)
        return self._idiotope

    def arbiter(self, rec: Mapping[str, Any]) -> Any:
        """The run's arbiter as its system configured it (None if it cannot be made here)."""
        label = rec["system"]
        if label not in self._arbiters:
            spec = (self.config.get("systems") or {}).get(label) or {}
            try:
                self._arbiters[label] = self.registry.create("arbiter", rec.get("arbiter") or spec.get("arbiter"),
                                                             **dict(spec.get("params") or {}))
            except (ArbiterInputError, KeyError, TypeError):
                self._arbiters[label] = None
        return self._arbiters[label]


@dataclass
class RunTrace:
    """One run with its trace (see the module)."""

    record: Mapping[str, Any]
    trace: dict[str, np.ndarray]
    cell: str
    cell_index: int
    settings: CellSettings

    @property
    def idiotope(self) -> np.ndarray:
        return self.settings.idiotope((self.trace["S1"].shape[1], self.trace["final_paratope"].shape[1]))

    def paratopes(self) -> np.ndarray:
        """P at every iteration's start (:func:`replay_paratope` with the cell's p_max)."""
        t = self.trace
        return replay_paratope(t["initial_paratope"], t["chosen"].astype(int), t["dominant"].astype(int),
                               t["tau"].astype(float), self.settings.p_max)

    def add_lockins(self, group: Any) -> None:
        """Add this run to a :class:`~arbiter_core.results.lockins.LockinGroup`, with what Sg needs."""
        arbiter = self.settings.arbiter(self.record)
        start = getattr(arbiter, "start_concentrations", None)
        group.add(self.record["run_id"], self.trace, idiotope=self.idiotope, arbiter=arbiter,
                  start_concentrations=None if start is None else np.asarray(start(self.trace["S1"].shape[1]), float),
                  paratopes=self.paratopes)


def read_trace(out: Path, rec: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """A record's trace, with S1 (a one-line error when missing or unreadable)."""
    path = out / rec["trace"]
    try:
        with np.load(path) as npz:
            tr = {k: npz[k] for k in npz.files}
    except FileNotFoundError:
        raise ArbiterInputError(f"{path}: trace of run {rec['run_id']!r} not found") from None
    except (ValueError, OSError) as exc:
        raise ArbiterInputError(f"{path}: not a readable trace ({exc})") from None
    if "S1" not in tr:
        raise ArbiterInputError(f"{path}: trace has no S1 column; rerun the experiment with this "
                                f"version of arbiter (--force) to record it")
    return tr


def run_traces(out_dir: str | os.PathLike, *, registry: Any = None) -> Iterator[RunTrace]:
    """Every run of ``out_dir`` that has a trace, in run-id order (an error when none has)."""
    out = Path(out_dir)
    meta, records = load_output(out)
    records = [r for r in records if r.get("trace")]
    if not records:
        raise ArbiterInputError(f"{out / RUNS_FILE}: no runs with traces; run with report: {{traces: true}}")
    config = meta.get("config") or {}
    swept = "cells" in config and "replications" not in config
    order = {str(c["id"]): k for k, c in enumerate(config["cells"])} if swept else {}
    cells: dict[str, CellSettings] = {}
    registries: dict[tuple[str, ...], Any] = {}
    for rec in records:
        cell = str(run_cell(config, rec)["id"]) if swept else ""
        if cell not in cells:
            cells[cell] = CellSettings(meta, run_config(meta, rec), registry, registries)
        yield RunTrace(rec, read_trace(out, rec), cell, order.get(cell, 0), cells[cell])
