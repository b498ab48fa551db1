"""Planning an experiment's runs, lazily: memory does not grow with the number of runs.

A plan is a sequence of *units*, each one :class:`~arbiter_core.experiments.model.Experiment`'s
worth of runs with its own run-id prefix and seed rule: a plain experiment is one unit, a
sweep one unit per cell (its id prefixes the run ids and its coordinates enter the seeds).
:meth:`Plan.tasks` yields every task that can start given the records so far, one at a
time, and :meth:`Plan.complete` says whether every stage could be planned (a stage
choosing the ``best`` system of an earlier one waits for that stage's runs).
:func:`plan` is the same as a list, for callers that want one.
"""
from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from arbiter_core.experiments.metrics import system_means
from arbiter_core.experiments.model import Experiment, StageSpec
from arbiter_core.experiments.sweep import Sweep, cell_id
from arbiter_core.experiments.tasks import RunSettings, RunTask, frozen_matrix


def derive_seed(base: int, *parts: Any) -> int:
    """A run's seed: a stable 63-bit hash of the base seed and the run's coordinates."""
    digest = hashlib.sha256(json.dumps([base, *parts], default=str).encode()).digest()
    return int.from_bytes(digest[:8], "little") & (2**63 - 1)


def run_id(stage: str, world: str, system: str, paratope: str, replicate: int, seed: int) -> str:
    """The stable id of a run, e.g. ``m1/M1/I_D/D1/0/812...``."""
    return f"{stage}/{world}/{system}/{paratope}/{replicate}/{seed}"


@dataclass(frozen=True)
class Unit:
    """One experiment's worth of runs in a plan: the experiment and the prefix of its run
    ids (``""``, or a sweep cell's id). Its runs' seeds derive from the experiment's seed,
    with its ``cell`` coordinates when it has them."""

    experiment: Experiment
    prefix: str = ""

    def seed(self, coords: tuple[Any, ...]) -> int:
        exp = self.experiment
        return derive_seed(exp.seed, exp.cell, *coords) if exp.cell else derive_seed(exp.seed, *coords)

    def run_id(self, coords: tuple[Any, ...], seed: int) -> str:
        rid = run_id(*coords, seed)
        return f"{self.prefix}/{rid}" if self.prefix else rid

    def settings(self) -> RunSettings:
        exp = self.experiment
        figures: dict[str, Any] = {}
        for label in exp.systems:
            for f in exp.figures.get(label, ()):
                figures.setdefault(f.name, f)
        return RunSettings(robot=exp.robot, components=exp.components, idiotope=frozen_matrix(exp.idiotope),
                           delta=exp.delta, p_max=exp.p_max, plugins=tuple(exp.plugins),
                           plugin_dir=None if exp.base_dir is None else str(exp.base_dir),
                           trace=bool(exp.report["traces"]), figures=tuple(figures.values()))


def as_unit(exp: Unit | Experiment) -> Unit:
    """``exp`` as a unit: a sweep cell's prefixed with its cell id."""
    if isinstance(exp, Unit):
        return exp
    return Unit(exp, cell_id(exp.cell) if exp.cell else "")


def units(exp: Experiment | Sweep) -> list[Unit]:
    """The units of a plan: the experiment itself, or one per sweep cell in product order."""
    return [as_unit(cell) for cell in exp.cells] if isinstance(exp, Sweep) else [as_unit(exp)]


class Plan:
    """The runs of an experiment or a sweep, planned lazily from the records so far."""

    def __init__(self, exp: Experiment | Sweep):
        self.exp = exp
        self.units = units(exp)
        self._settings = [u.settings() for u in self.units]

    def tasks(self, records: Iterable[Mapping[str, Any]] = ()) -> Iterator[RunTask]:
        """Every task that can start given ``records``: each unit's stages in order, a
        stage's ``best`` entries once its earlier stage's runs are all in ``records``."""
        records = list(records)
        for unit, settings in zip(self.units, self._settings):
            for stage in unit.experiment.stages:
                labels = resolve_stage(unit, stage, records)
                if labels is None:
                    labels = [e for e in stage.systems if isinstance(e, str)]  # the known ones start now
                yield from stage_tasks(unit, stage, labels, settings)

    def complete(self, records: Iterable[Mapping[str, Any]] = ()) -> bool:
        """Whether every stage of every unit can be planned (no ``best`` entry waits)."""
        records = list(records)
        return all(resolve_stage(u, s, records) is not None for u in self.units for s in u.experiment.stages)


def stage_tasks(unit: Unit | Experiment, stage: StageSpec, labels: Iterable[str],
                settings: RunSettings | None = None) -> Iterator[RunTask]:
    """The run tasks of ``stage`` for the given system labels, one at a time."""
    unit = as_unit(unit)
    exp = unit.experiment
    settings = settings or unit.settings()
    for label in labels:
        system = exp.systems[label]
        for pname, count in stage.runs.items():
            values = frozen_matrix(exp.paratopes[pname])
            for rep in range(count):
                coords = (stage.name, stage.world, label, pname, rep)
                seed = unit.seed(coords)
                yield RunTask(run_id=unit.run_id(coords, seed), stage=stage.name, world=stage.world,
                              world_options=stage.world_options, time_limit=stage.time_limit, system=label,
                              arbiter=system.arbiter, params=system.params,
                              uses_concentrations=bool(exp.uses_concentrations.get(label)),
                              figures=tuple(exp.figures.get(label, ())), paratope=pname,
                              paratope_values=values, replicate=rep, seed=seed, settings=settings,
                              cell=exp.cell or None)


def is_run_of(unit: Unit, stage: StageSpec, record: Mapping[str, Any]) -> bool:
    """Whether ``record`` is one of the planned runs of ``stage`` in ``unit``: its id is the
    one planned for its system, paratope and replicate (read from the id's end when the
    record does not name them), the replicate within the stage's count."""
    rid = str(record.get("run_id", ""))
    tail = rid.rsplit("/", 3)   # [..., paratope, replicate, seed]
    if len(tail) < 4:
        return False
    paratope = record.get("paratope", tail[1])
    rep = record.get("replicate", int(tail[2]) if tail[2].isdigit() else None)
    count = stage.runs.get(paratope)
    if count is None or not isinstance(rep, int) or not 0 <= rep < count:
        return False
    coords = (stage.name, stage.world, record.get("system"), paratope, rep)
    return rid == unit.run_id(coords, unit.seed(coords))


def resolve_stage(unit: Unit | Experiment, stage: StageSpec,
                  records: Iterable[Mapping[str, Any]]) -> list[str] | None:
    """The system labels of ``stage``, choosing each ``best`` entry from the records of
    its stage; ``None`` while a stage it depends on is incomplete. Its memory does not
    grow with the planned runs: records are checked one by one against the plan."""
    unit = as_unit(unit)
    exp = unit.experiment
    records = list(records)
    labels: list[str] = []
    for entry in stage.systems:
        if isinstance(entry, str):
            labels.append(entry)
            continue
        ref = exp.stage(entry.stage)
        ref_labels = resolve_stage(unit, ref, records)
        if ref_labels is None:
            return None
        wanted = set(ref_labels)
        got = {r["run_id"]: r for r in records if r.get("system") in wanted and is_run_of(unit, ref, r)}
        if len(got) < len(ref_labels) * ref.runs_per_system:
            return None
        per_system = system_means(sorted(got.values(), key=lambda r: str(r["run_id"])), exp.baselines)
        key = {"F": "F", "T": "T", "stalls": "stalls"}[entry.by]
        among = [s for s in entry.among if entry.named or s not in exp.baselines] or list(entry.among)
        best = min(among, key=lambda s: (per_system[s][key], among.index(s)))
        labels.append(best)
    return list(dict.fromkeys(labels))


def plan(exp: Experiment | Sweep, records: Iterable[Mapping[str, Any]] = ()) -> tuple[list[RunTask], bool]:
    """Every task that can be planned given ``records`` (as a list) and whether the plan is
    complete; :class:`Plan` yields them one at a time instead."""
    records = list(records)
    p = Plan(exp)
    return list(p.tasks(records)), p.complete(records)
