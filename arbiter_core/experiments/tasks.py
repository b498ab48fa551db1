"""What crosses from the driver to a worker and back: a run's task and its record.

A :class:`RunTask` is one run: its coordinates (stage, world, system, paratope,
replicate), its seed and id, the arbiter and its parameters, the initial paratope, and
the :class:`RunSettings` every run of its experiment shares. Tasks are frozen and
picklable (names, numbers and tuples), so any executor can send them to any process;
:func:`~arbiter_core.experiments.experiment.execute_task` turns one into a
:class:`RunResult`: the :class:`RunRecord` (one line of ``runs.jsonl``) and the run's
compact trace.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arbiter_core.figures import RunFigure

Matrix = tuple[tuple[float, ...], ...]


def frozen_matrix(matrix: Any) -> Matrix | None:
    """A matrix as a tuple of rows of floats (picklable, immutable); None stays None."""
    if matrix is None:
        return None
    return tuple(tuple(row) for row in np.asarray(matrix, dtype=float).tolist())


@dataclass(frozen=True)
class RunSettings:
    """What every run of one experiment (one sweep cell) shares.

    ``figures`` names the arbiter figures every record of the experiment carries (each
    one declared by some system's arbiter, :attr:`~arbiter_core.Arbiter.figures`; null in
    the records of the others), in the order the records list them."""

    robot: str
    components: Mapping[str, Mapping[str, Any]]
    idiotope: Matrix | None
    delta: float | None
    p_max: float
    plugins: tuple[str, ...]
    plugin_dir: str | None
    trace: bool
    figures: tuple[RunFigure, ...] = ()


@dataclass(frozen=True)
class RunTask:
    """One run to execute (see the module docstring); ``cell`` is the sweep cell it belongs
    to (axis name -> value), None outside a sweep; ``figures`` are those its own arbiter declares."""

    run_id: str
    stage: str
    world: str
    world_options: Mapping[str, Any]
    time_limit: float | None
    system: str
    arbiter: str
    params: Mapping[str, Any]
    uses_concentrations: bool
    figures: tuple[RunFigure, ...]
    paratope: str
    paratope_values: Matrix
    replicate: int
    seed: int
    settings: RunSettings
    cell: Mapping[str, Any] | None = None

    def where(self) -> str:
        """``run ID (stage S, system X, paratope P, seed N)``, for errors."""
        return (f"run {self.run_id} (stage {self.stage}, system {self.system}, paratope {self.paratope}, "
                f"seed {self.seed})")


@dataclass(frozen=True)
class RunRecord:
    """A run's outcome, as ``runs.jsonl`` keeps it (:meth:`as_json`, one line per run).

    ``figures`` holds the arbiter figures the record carries with their values (None for a
    figure the run's arbiter does not declare, or could not define), ``statistics`` the
    names the arbiter's :meth:`~arbiter_core.Arbiter.statistics` reported, ``extra`` the
    fields other layers add (the lock-ins), written after them."""

    run_id: str
    stage: str
    world: str
    system: str
    arbiter: str
    paratope: str
    replicate: int
    seed: int
    T: float
    stalls: int
    completed: bool
    iterations: int
    doors_crossed: int
    collisions: int
    mu_rate: float
    mu_count: int
    stall_iterations: int
    free_iterations: int
    mu_rate_stall: float | None
    mu_rate_free: float | None
    episode_figures: Mapping[str, float | None]
    antibody_usage: tuple[int, ...]
    trace: str | None
    wall_time: float
    statistic_figures: Mapping[str, float | None]
    statistics: tuple[str, ...]
    extra: Mapping[str, Any] = field(default_factory=dict)
    cell: Mapping[str, Any] | None = None

    def as_json(self) -> dict[str, Any]:
        """The record as written to runs.jsonl: its fields in order, the episode figures after
        ``mu_rate_free`` and the statistics after ``wall_time``; ``cell`` only in a sweep."""
        out: dict[str, Any] = {}
        for name in RECORD_HEAD:
            out[name] = getattr(self, name)
        out.update(self.episode_figures)
        out["antibody_usage"] = list(self.antibody_usage)
        out["trace"], out["wall_time"] = self.trace, self.wall_time
        out.update(self.statistic_figures)
        out["statistics"] = list(self.statistics)
        out.update(self.extra)
        if self.cell is not None:
            out["cell"] = dict(self.cell)
        return out


#: The record's fields up to the episode figures, in runs.jsonl's order.
RECORD_HEAD = ("run_id", "stage", "world", "system", "arbiter", "paratope", "replicate", "seed", "T", "stalls",
               "completed", "iterations", "doors_crossed", "collisions", "mu_rate", "mu_count",
               "stall_iterations", "free_iterations", "mu_rate_stall", "mu_rate_free")


@dataclass(frozen=True)
class RunResult:
    """What a worker returns for a task: its record and its compact trace (None when not kept)."""

    record: RunRecord
    trace: Mapping[str, np.ndarray] | None = None
