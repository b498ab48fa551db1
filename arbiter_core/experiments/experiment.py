"""Experiment planning and execution: each stage's runs, one run, and the whole experiment.

:func:`run_experiment` plans the runs, skips those already in ``runs.jsonl``, sends
the rest to an executor and writes each result as it arrives; given a ``report``
builder (:func:`arbiter_core.views.report.build_report`, as ``arbiter run`` passes) it
then builds the report. The configuration is :mod:`arbiter_core.experiments.config`,
the output directory :mod:`arbiter_core.experiments.output`.
"""
from __future__ import annotations

import hashlib
import json
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError, RunError
from arbiter_core.lockins import lockin_counts
from arbiter_core.registry import Registry
from arbiter_core.experiments.components import experiment_registry
from arbiter_core.experiments.executors import make_executor
from arbiter_core.experiments.metrics import system_means
from arbiter_core.experiments.model import Experiment, StageSpec
from arbiter_core.experiments.output import (RUNS_FILE, TRACE_DIR, OutputLock, RunWriter, check_output, compact_trace,
                                             make_output_dir, prepare_output, trace_name)
from arbiter_core.experiments.progress import make_progress
from arbiter_core.experiments.provenance import collect as collect_provenance
from arbiter_core.experiments.sweep import Sweep, cell_id

#: What :func:`run_experiment` calls to build the report once the runs are done:
#: ``report(out_dir, registry=..., run_wall_time=..., runs_this_session=...)`` returning the
#: summary, e.g. :func:`arbiter_core.views.report.build_report`.
ReportBuilder = Callable[..., dict[str, Any]]


# -- planning -------------------------------------------------------------------------------

def derive_seed(base: int, *parts: Any) -> int:
    """A run's seed: a stable 63-bit hash of the base seed and the run's coordinates."""
    digest = hashlib.sha256(json.dumps([base, *parts], default=str).encode()).digest()
    return int.from_bytes(digest[:8], "little") & (2**63 - 1)


def run_id(stage: str, world: str, system: str, paratope: str, replicate: int, seed: int) -> str:
    """The stable id of a run, e.g. ``m1/M1/I_D/D1/0/812...``."""
    return f"{stage}/{world}/{system}/{paratope}/{replicate}/{seed}"


def resolve_stage(exp: Experiment, stage: StageSpec,
                  records: Iterable[Mapping[str, Any]]) -> list[str] | None:
    """The system labels of ``stage``, choosing each ``best`` entry from the records of
    its stage; ``None`` while a stage it depends on is incomplete."""
    records = list(records)
    labels: list[str] = []
    for entry in stage.systems:
        if isinstance(entry, str):
            labels.append(entry)
            continue
        ref = exp.stage(entry.stage)
        ref_labels = resolve_stage(exp, ref, records)
        if ref_labels is None:
            return None
        expected = {t["run_id"] for t in stage_tasks(exp, ref, ref_labels)}
        got = [r for r in records if r.get("run_id") in expected]
        if len({r["run_id"] for r in got}) < len(expected):
            return None
        per_system = system_means(got, exp.baselines)
        key = {"F": "F", "T": "T", "stalls": "stalls"}[entry.by]
        among = [s for s in entry.among if entry.named or s not in exp.baselines] or list(entry.among)
        best = min(among, key=lambda s: (per_system[s][key], among.index(s)))
        labels.append(best)
    return list(dict.fromkeys(labels))


def stage_tasks(exp: Experiment, stage: StageSpec, labels: Iterable[str]) -> list[dict[str, Any]]:
    """The run tasks of ``stage`` for the given system labels (plain dicts, see :func:`execute_task`)."""
    tasks = []
    for label in labels:
        system = exp.systems[label]
        for pname, count in stage.runs.items():
            for rep in range(count):
                coords = (stage.name, stage.world, label, pname, rep)
                seed = derive_seed(exp.seed, exp.cell, *coords) if exp.cell else derive_seed(exp.seed, *coords)
                rid = run_id(*coords, seed)
                if exp.cell:  # a sweep's cell: its id prefixes the run id
                    rid = f"{cell_id(exp.cell)}/{rid}"
                tasks.append({
                    "run_id": rid, "stage": stage.name, "world": stage.world,
                    "world_options": stage.world_options, "system": label, "arbiter": system.arbiter,
                    "params": system.params, "paratope": pname,
                    "paratope_values": exp.paratopes[pname].tolist(), "replicate": rep, "seed": seed,
                    "robot": exp.robot,
                    "idiotope": None if exp.idiotope is None else exp.idiotope.tolist(),
                    "time_limit": stage.time_limit, "delta": exp.delta, "p_max": exp.p_max,
                    "components": exp.components, "plugins": list(exp.plugins),
                    "plugin_dir": None if exp.base_dir is None else str(exp.base_dir),
                    "trace": bool(exp.report["traces"]),
                    "uses_concentrations": exp.uses_concentrations.get(label),
                })
                if exp.cell:
                    tasks[-1]["cell"] = exp.cell
    return tasks


def plan(exp: Experiment | Sweep, records: Iterable[Mapping[str, Any]]) -> tuple[list[dict[str, Any]], bool]:
    """Every task that can be planned given ``records`` and whether the plan is
    complete (False while a stage waits for an earlier one). For a :class:`Sweep`,
    every cell's tasks (each cell's ``best`` entries chosen from its own runs)."""
    records = list(records)
    if isinstance(exp, Sweep):
        plans = [plan(cell, records) for cell in exp.cells]
        return [t for tasks, _ in plans for t in tasks], all(complete for _, complete in plans)
    tasks: list[dict[str, Any]] = []
    complete = True
    for stage in exp.stages:
        static = [e for e in stage.systems if isinstance(e, str)]
        labels = resolve_stage(exp, stage, records)
        if labels is None:
            complete = False
            labels = static  # the systems already known can start now
        tasks.extend(stage_tasks(exp, stage, labels))
    return tasks, complete


def _experiments(exp: Experiment | Sweep) -> list[Experiment]:
    """The experiments the hooks hear of: one, or a sweep's cells (with the sweep's summary)."""
    return exp.cells if isinstance(exp, Sweep) else [exp]


# -- one run (in a worker) -------------------------------------------------------------------

def execute_task(task: Mapping[str, Any], registry: Registry | None = None) -> dict[str, Any]:
    """Run one task: an episode, summarized as a runs.jsonl record plus its compact trace.

    Called in worker processes; the registry is built once per process. A run that
    raises is a :class:`~arbiter_core.errors.RunError` naming it (an input error stays
    an :class:`~arbiter_core.errors.ArbiterInputError`, with the run's name in front).
    """
    reg = registry or experiment_registry(task.get("plugins") or (), task.get("plugin_dir"))
    t0 = time.perf_counter()
    try:
        res = _episode(task, reg)
    except Exception as exc:  # noqa: BLE001 - re-raised, naming the run
        where = (f"run {task['run_id']} (stage {task['stage']}, system {task['system']}, "
                 f"paratope {task['paratope']}, seed {task['seed']}) failed: {type(exc).__name__}: {exc}")
        raise (ArbiterInputError if isinstance(exc, ArbiterInputError) else RunError)(where) from exc
    return _summarize(task, reg, res, t0)


def _episode(task: Mapping[str, Any], reg: Registry) -> Any:
    from arbiter_core.episode import run_episode
    return run_episode(task["world"], task["arbiter"], np.asarray(task["paratope_values"], dtype=float),
                      task["seed"], robot=task["robot"], idiotope=task.get("idiotope"),
                      arbiter_params=task.get("params") or {}, time_limit=task.get("time_limit"),
                      delta=task.get("delta"), world_options=task.get("world_options") or {},
                      components=task.get("components") or {}, p_max=task.get("p_max", 1.0),
                      record_trace=bool(task.get("trace", True)), run_id=task["run_id"], registry=reg)


def _summarize(task: Mapping[str, Any], reg: Registry, res: Any, t0: float) -> dict[str, Any]:
    uses_c = task.get("uses_concentrations")
    if uses_c is None:
        uses_c = bool(getattr(reg.get("arbiter", task["arbiter"]), "uses_concentrations", False))
    free = res.iterations - res.stall_iterations
    rate_stall = res.difference_rate_stall
    rate_free = res.difference_rate_free
    record = {
        "run_id": task["run_id"], "stage": task["stage"], "world": task["world"], "system": task["system"],
        "arbiter": task["arbiter"], "paratope": task["paratope"], "replicate": task["replicate"],
        "seed": task["seed"],
        "T": float(res.T), "stalls": int(res.stalls), "completed": bool(res.completed),
        "iterations": int(res.iterations), "doors_crossed": int(res.doors_crossed),
        "collisions": int(res.collisions),
        "mu_rate": float(res.mu_rate), "mu_count": int(res.mu_count),
        "stall_iterations": int(res.stall_iterations), "free_iterations": int(free),
        "mu_rate_stall": rate_stall, "mu_rate_free": rate_free,
        "idiotypic_difference_stall": rate_stall if uses_c else None,
        "idiotypic_difference_free": rate_free if uses_c else None,
        "antibody_usage": [int(u) for u in res.antibody_usage],
        "trace": f"{TRACE_DIR}/{trace_name(task['run_id'])}" if task.get("trace", True) else None,
        "wall_time": round(time.perf_counter() - t0, 4),
    }
    record.update(statistics_fields(record, res.arbiter_statistics))
    record["statistics"] = sorted(res.arbiter_statistics)
    trace = None
    if task.get("trace", True):
        trace = compact_trace(res, uses_c)
    record.update(lockin_fields(trace))
    if "cell" in task:
        record["cell"] = task["cell"]
    return {"record": record, "trace": trace}


def lockin_fields(trace: Mapping[str, np.ndarray] | None) -> dict[str, int | None]:
    """``lockins`` and ``lockin_iterations`` of a run (:mod:`arbiter_core.lockins`), from its
    compact trace; None when the run kept no trace or no S1 (no network)."""
    if trace is None or "S1" not in trace:
        return {"lockins": None, "lockin_iterations": None}
    count, iterations = lockin_counts(trace["chosen"], trace["tau"], trace["S1"])
    return {"lockins": count, "lockin_iterations": iterations}


#: Arbiter statistics every run record carries, null when the run's arbiter reports none.
RECORD_STATISTICS = ("concentration_memory",)


def statistics_fields(record: Mapping[str, Any], statistics: Mapping[str, float | None]) -> dict[str, Any]:
    """The record fields of an arbiter's :meth:`~arbiter_core.Arbiter.statistics`: each name
    of :data:`RECORD_STATISTICS` (None unless reported) plus every name the arbiter reports."""
    clash = sorted(set(statistics) & set(record))
    if clash:
        raise ArbiterInputError(
            f"arbiter {record.get('arbiter')!r}: statistics() name {clash[0]!r} clashes with a run record field")
    return {**dict.fromkeys(RECORD_STATISTICS), **statistics}


# -- running ----------------------------------------------------------------------------------

def run_experiment(exp: Experiment | Sweep, out_dir: str | os.PathLike, *, executor: Any | None = None,
                   executor_kind: str | None = None, workers: int | None = None,
                   address: str | None = None, force: bool = False, registry: Registry | None = None,
                   progress: bool | None = None, report: ReportBuilder | None = None,
                   log: Callable[[str], None] | None = None, timeout: float | None = None,
                   progress_interval: float = 5.0) -> dict[str, Any]:
    """Run every planned run of ``exp`` not yet in ``out_dir``/runs.jsonl, then call ``report``.

    ``executor`` is a ready :class:`~arbiter_core.executor.Executor`, or one is made
    from ``executor_kind``/``workers``/``address``/``timeout`` (each defaulting to the
    config's ``executor`` section). ``registry`` (default: the entry points plus the config's
    ``plugins``) is used for validation and hooks, and for the runs themselves when
    they run in-process. ``out_dir`` is locked for the whole run (a second run on it is
    refused). ``progress``: a bar (True), nothing (False), or by default a bar on a
    terminal and a plain line every ``progress_interval`` seconds elsewhere.
    ``report`` (a :data:`ReportBuilder`) builds the report when the runs are done.
    Returns its summary (also written to ``summary.json``), or ``{}`` without ``report``.
    """
    out = Path(out_dir)
    log = log or (lambda msg: print(msg, file=sys.stderr))
    reg = registry or experiment_registry(exp.plugins, exp.base_dir)
    check_output(out)
    own_executor = executor is None
    if executor is None:
        kind = executor_kind or exp.executor["kind"]
        if executor_kind is None and address is not None:
            kind = "dask"
        executor = make_executor(reg, kind, workers=workers if workers is not None else exp.executor["workers"],
                                 address=address if address is not None else exp.executor["address"],
                                 timeout=timeout if timeout is not None else exp.executor.get("timeout"))
    lock = OutputLock(out)
    try:
        make_output_dir(out)
        lock.acquire()
        records = prepare_output(exp, out, force=force, provenance=collect_provenance(exp, reg))
        fn = partial(execute_task, registry=registry) if (registry is not None and executor.in_process) \
            else execute_task
        for one in _experiments(exp):
            reg.notify("arbiter_experiment_start", experiment=one)
        done = {r["run_id"] for r in records}
        total = exp.total_runs
        started = time.perf_counter()
        bar = make_progress(total, len(done), progress, interval=progress_interval)
        n_new = 0
        finished = False
        try:
            with RunWriter(out, done) as writer:
                while True:
                    tasks, complete = plan(exp, records)
                    todo = [t for t in tasks if t["run_id"] not in done]
                    if not todo:
                        if complete:
                            break
                        raise RuntimeError("experiment planning is stuck: a stage waits for runs that cannot start")
                    try:
                        for result in executor.map_unordered(fn, todo, [t["run_id"] for t in todo]):
                            if writer.write(result):
                                records.append(result["record"])
                                done.add(result["record"]["run_id"])
                                n_new += 1
                                bar.update(1)
                    except RunError as exc:
                        raise RunError(f"{exc}; the {len(done)} finished runs are kept in {out / RUNS_FILE}, "
                                       f"and rerunning the same command resumes from them") from exc
            finished = True
        finally:
            bar.close(finished)
        elapsed = time.perf_counter() - started
        log(f"{exp.name}: {n_new} runs done in {elapsed:.1f} s ({len(done) - n_new} already in {out / RUNS_FILE}) "
            f"on {executor.describe()}")
    finally:
        lock.release()
        if own_executor:
            executor.close()
    summary: dict[str, Any] = {}
    if report is not None:
        summary = report(out, registry=reg, run_wall_time=elapsed, runs_this_session=n_new)
    for one in _experiments(exp):
        reg.notify("arbiter_experiment_end", experiment=one, summary=summary)
    return summary
