"""The validated experiment: its systems, stages and the :class:`Experiment` itself."""
from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.figures import RunFigure

#: The metrics a stage's ``best`` entry may choose by.
METRICS = ("F", "T", "stalls")


@dataclass(frozen=True)
class SystemSpec:
    """A control system: a label, the registered arbiter it uses, and its parameters."""

    label: str
    arbiter: str
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class BestOf:
    """A stage's system chosen from an earlier stage's outcome: the one of ``among``
    with the lowest mean ``by`` (F, T or stalls) in stage ``stage``. ``named`` is false
    for ``best: all``, which leaves out the baseline systems (:attr:`Arbiter.baseline`)."""

    among: tuple[str, ...]
    stage: str
    by: str = "F"
    named: bool = field(default=True, compare=False)


@dataclass(frozen=True)
class StageSpec:
    """One stage: a world, its systems and the replicates per initial paratope."""

    name: str
    world: str
    systems: tuple[str | BestOf, ...]
    runs: dict[str, int]
    time_limit: float | None
    world_options: dict[str, Any]

    @property
    def runs_per_system(self) -> int:
        return sum(self.runs.values())


@dataclass
class Experiment:
    """A validated experiment configuration (what the ``arbiter_experiment_*`` hooks receive)."""

    name: str
    path: Path | None
    config: dict[str, Any]            # the normalized configuration, defaults filled in
    seed: int
    robot: str
    delta: float | None
    p_max: float
    plugins: tuple[str, ...]
    components: dict[str, dict[str, Any]]
    paratopes: dict[str, np.ndarray]
    idiotope: np.ndarray | None
    systems: dict[str, SystemSpec]
    reference: str
    stages: list[StageSpec]
    executor: ExecutorSettings
    report: dict[str, Any]
    fingerprint: str = ""
    #: The sweep cell this experiment is (axis name -> value); empty outside a sweep.
    cell: dict[str, Any] = field(default_factory=dict)
    antibodies: tuple[str, ...] = ()
    antigens: tuple[str, ...] = ()
    uses_concentrations: dict[str, bool] = field(default_factory=dict)
    #: Per system label, the figures its arbiter declares (:attr:`arbiter_core.Arbiter.figures`).
    figures: dict[str, tuple[RunFigure, ...]] = field(default_factory=dict)
    #: Per stage, the time limit its runs end at (the stage's, else its world's own) and the
    #: iteration length (``delta``, else the robot's): what bounds a run's iterations.
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)
    #: The labels of systems whose arbiter is a baseline (:attr:`arbiter_core.Arbiter.baseline`).
    baselines: frozenset[str] = frozenset()
    #: The config file's directory: ``plugins`` modules not found on sys.path are looked for there.
    base_dir: Path | None = None

    def stage(self, name: str) -> StageSpec:
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(name)

    @property
    def total_runs(self) -> int:
        """Runs planned over all stages (a stage's chosen systems counted once each)."""
        return sum(len(s.systems) * s.runs_per_system for s in self.stages)

    @property
    def max_iterations(self) -> int | None:
        """The most iterations the planned runs can take (each runs to its time limit at most);
        None when a stage's limits are not known (the experiment was not checked)."""
        if any(s.name not in self.limits for s in self.stages):
            return None
        return sum(len(s.systems) * s.runs_per_system * int(self.limits[s.name][0] / self.limits[s.name][1] + 1)
                   for s in self.stages)


def fingerprint(config: Mapping[str, Any]) -> str:
    """A hash of everything in a normalized config that changes what a run produces
    (not the name, description, executor or report options, nor file names of
    paratopes: only their values)."""
    c = {k: v for k, v in config.items() if k not in ("name", "description", "executor", "report")}
    c["paratopes"] = {n: p["sha256"] if p["sha256"] is not None else p  # generated, not yet drawn
                      for n, p in config["paratopes"].items()}
    if config.get("idiotope"):
        c["idiotope"] = config["idiotope"]["sha256"]
    return hashlib.sha256(json.dumps(c, sort_keys=True, default=str).encode()).hexdigest()[:20]


