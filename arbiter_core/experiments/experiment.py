"""Running an experiment: one run (in a worker) and the whole experiment (in the driver).

:func:`run_experiment` plans the runs lazily (:class:`~arbiter_core.experiments.planning.Plan`),
skips those already in ``runs.jsonl``, sends the rest to an executor in batches and writes
each result as it arrives; given a ``report`` builder
(:func:`arbiter_core.views.report.build_report`, as ``arbiter run`` passes) it then builds
the report. A plan above ``max_runs`` is refused before anything is touched, and a run
that fails before its first record leaves the output directory as it found it. The
configuration is :mod:`arbiter_core.experiments.config`, the output directory
:mod:`arbiter_core.experiments.output`.
"""
from __future__ import annotations

import itertools
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError, RunError
from arbiter_core.executor import Executor
from arbiter_core.lockins import lockin_counts
from arbiter_core.registry import Registry
from arbiter_core.experiments.components import experiment_registry
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments.model import Experiment
from arbiter_core.experiments.output import (RUNS_FILE, TRACE_DIR, OutputLock, OutputSnapshot, RunWriter,
                                             check_output, compact_trace, make_output_dir, prepare_output,
                                             trace_name)
from arbiter_core.experiments.planning import Plan
from arbiter_core.experiments.progress import make_progress
from arbiter_core.experiments.provenance import collect as collect_provenance
from arbiter_core.experiments.sweep import Sweep
from arbiter_core.experiments.tasks import RECORD_HEAD, RunRecord, RunResult, RunTask

#: What :func:`run_experiment` calls to build the report once the runs are done:
#: ``report(out_dir, registry=..., run_wall_time=..., runs_this_session=...)`` returning the
#: summary, e.g. :func:`arbiter_core.views.report.build_report`.
ReportBuilder = Callable[..., dict[str, Any]]
#: The largest plan ``arbiter run`` starts without ``--max-runs`` (0: no limit).
MAX_RUNS = 100_000
#: Tasks handed to the executor at a time: the plan is never held whole.
BATCH = 512


# -- one run (in a worker) -------------------------------------------------------------------

def execute_task(task: RunTask, registry: Registry | None = None) -> RunResult:
    """Run one task: an episode, summarized as a runs.jsonl record plus its compact trace.

    Called in worker processes; the registry is built once per process. A run that
    raises is a :class:`~arbiter_core.errors.RunError` naming it (an input error stays
    an :class:`~arbiter_core.errors.ArbiterInputError`, with the run's name in front).
    """
    reg = registry or experiment_registry(task.settings.plugins, task.settings.plugin_dir)
    t0 = time.perf_counter()
    try:
        res = _episode(task, reg)
    except Exception as exc:  # noqa: BLE001 - re-raised, naming the run
        where = f"{task.where()} failed: {type(exc).__name__}: {exc}"
        raise (ArbiterInputError if isinstance(exc, ArbiterInputError) else RunError)(where) from exc
    trace = compact_trace(res, task.uses_concentrations) if task.settings.trace else None
    return RunResult(run_record(task, res, round(time.perf_counter() - t0, 4), trace), trace)


def _episode(task: RunTask, reg: Registry) -> Any:
    from arbiter_core.episode import run_episode
    s = task.settings
    return run_episode(task.world, task.arbiter, np.asarray(task.paratope_values, dtype=float), task.seed,
                       robot=s.robot, idiotope=None if s.idiotope is None else np.asarray(s.idiotope, dtype=float),
                       arbiter_params=dict(task.params), time_limit=task.time_limit, delta=s.delta,
                       world_options=dict(task.world_options), components=dict(s.components), p_max=s.p_max,
                       record_trace=s.trace, run_id=task.run_id, registry=reg)


def run_record(task: RunTask, res: Any, wall_time: float, trace: Mapping[str, np.ndarray] | None) -> RunRecord:
    """The record of one finished run: the episode's outcome, the arbiter figures every
    record of the experiment carries (:func:`figure_fields`) and the lock-ins."""
    episode, statistic = figure_fields(task, res)
    return RunRecord(
        run_id=task.run_id, stage=task.stage, world=task.world, system=task.system, arbiter=task.arbiter,
        paratope=task.paratope, replicate=task.replicate, seed=task.seed,
        T=float(res.T), stalls=int(res.stalls), completed=bool(res.completed), iterations=int(res.iterations),
        doors_crossed=int(res.doors_crossed), collisions=int(res.collisions), mu_rate=float(res.mu_rate),
        mu_count=int(res.mu_count), stall_iterations=int(res.stall_iterations),
        free_iterations=int(res.iterations - res.stall_iterations),
        mu_rate_stall=res.difference_rate_stall, mu_rate_free=res.difference_rate_free,
        episode_figures=episode, antibody_usage=tuple(int(u) for u in res.antibody_usage),
        trace=f"{TRACE_DIR}/{trace_name(task.run_id)}" if task.settings.trace else None, wall_time=wall_time,
        statistic_figures=statistic, statistics=tuple(sorted(res.arbiter_statistics)),
        extra=lockin_fields(trace), cell=task.cell)


def figure_fields(task: RunTask, res: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """The arbiter figures of a run's record, as (figures taken from the episode, figures
    its arbiter's ``statistics()`` reports): every figure the experiment's arbiters declare
    (:attr:`~arbiter_core.Arbiter.figures`), None unless this run's arbiter declares it, and
    every name the arbiter reports. A figure that is a record field already (``mu_rate``) is
    not written twice."""
    own = {f.name for f in task.figures}
    episode = {f.name: (getattr(res, f.source) if f.name in own else None)
               for f in task.settings.figures if f.source is not None and f.source not in RECORD_HEAD}
    clash = sorted(set(res.arbiter_statistics) & (set(RECORD_HEAD) | set(episode) | set(RECORD_FIELDS)))
    if clash:
        raise ArbiterInputError(
            f"arbiter {task.arbiter!r}: statistics() name {clash[0]!r} clashes with a run record field")
    statistic = {f.name: None for f in task.settings.figures if f.source is None}
    return episode, {**statistic, **res.arbiter_statistics}


#: The record's fields after its figures, which no statistic may take.
RECORD_FIELDS = ("antibody_usage", "trace", "wall_time", "statistics", "lockins", "lockin_iterations", "cell")


def lockin_fields(trace: Mapping[str, np.ndarray] | None) -> dict[str, int | None]:
    """``lockins`` and ``lockin_iterations`` of a run (:mod:`arbiter_core.lockins`), from its
    compact trace; None when the run kept no trace or no S1 (no network)."""
    if trace is None or "S1" not in trace:
        return {"lockins": None, "lockin_iterations": None}
    count, iterations = lockin_counts(trace["chosen"], trace["tau"], trace["S1"])
    return {"lockins": count, "lockin_iterations": iterations}


# -- running ----------------------------------------------------------------------------------

def check_plan_size(exp: Experiment | Sweep, max_runs: int | None) -> None:
    """Refuse a plan of more than ``max_runs`` runs (None or 0: no limit), in one line."""
    if max_runs and exp.total_runs > max_runs:
        raise ArbiterInputError(f"{exp.name}: plans {exp.total_runs:,} runs, more than --max-runs {max_runs:,}; "
                                f"give --max-runs {exp.total_runs} (or 0, no limit) to run it anyway")


def batches(tasks: Iterable[RunTask], size: int = BATCH) -> Iterator[list[RunTask]]:
    """``tasks`` in lists of at most ``size``."""
    it = iter(tasks)
    while batch := list(itertools.islice(it, size)):
        yield batch


def run_experiment(exp: Experiment | Sweep, out_dir: str | os.PathLike, *,
                   executor: Executor | ExecutorSettings | None = None, force: bool = False,
                   registry: Registry | None = None, progress: bool | None = None,
                   report: ReportBuilder | None = None, log: Callable[[str], None] | None = None,
                   progress_interval: float = 5.0, max_runs: int | None = None) -> dict[str, Any]:
    """Run every planned run of ``exp`` not yet in ``out_dir``/runs.jsonl, then call ``report``.

    ``executor`` is a ready :class:`~arbiter_core.executor.Executor` or the
    :class:`~arbiter_core.experiments.execution.ExecutorSettings` to make one with (default:
    the config's ``executor`` section). ``registry`` (default: the entry points plus the
    config's ``plugins``) is used for validation and hooks, and for the runs themselves
    when they run in-process. A plan of more than ``max_runs`` runs is refused (None: no
    limit). ``out_dir`` is locked for the whole run (a second run on it is refused); a run
    that fails before its first record leaves it as it was. ``progress``: a bar (True),
    nothing (False), or by default a bar on a terminal and a plain line every
    ``progress_interval`` seconds elsewhere. ``report`` (a :data:`ReportBuilder`) builds the
    report when the runs are done. Returns its summary, or ``{}`` without ``report``.
    """
    out = Path(out_dir)
    log = log or (lambda msg: print(msg, file=sys.stderr))
    check_plan_size(exp, max_runs)
    reg = registry or experiment_registry(exp.plugins, exp.base_dir)
    check_output(out)
    own_executor = not isinstance(executor, Executor)
    runner = executor if isinstance(executor, Executor) else (executor or exp.executor).make(reg)
    session = Session(exp, out, runner, registry, force=force, progress=progress, interval=progress_interval)
    try:
        session.run(reg)
    finally:
        if own_executor:
            runner.close()
    log(f"{exp.name}: {session.n_new} runs done in {session.elapsed:.1f} s ({len(session.done) - session.n_new} "
        f"already in {out / RUNS_FILE}) on {runner.describe()}")
    summary: dict[str, Any] = {}
    if report is not None:
        summary = report(out, registry=reg, run_wall_time=session.elapsed, runs_this_session=session.n_new)
    for one in _experiments(exp):
        reg.notify("arbiter_experiment_end", experiment=one, summary=summary)
    return summary


def _experiments(exp: Experiment | Sweep) -> list[Experiment]:
    """The experiments the hooks hear of: one, or a sweep's cells (with the sweep's summary)."""
    return exp.cells if isinstance(exp, Sweep) else [exp]


class Session:
    """One ``arbiter run`` on an output directory: lock it, take or reopen it, run what is
    missing through the executor and write each result; counts what it did."""

    def __init__(self, exp: Experiment | Sweep, out: Path, executor: Executor, registry: Registry | None, *,
                 force: bool = False, progress: bool | None = None, interval: float = 5.0):
        self.exp, self.out, self.executor, self.force = exp, out, executor, force
        self.fn = partial(execute_task, registry=registry) if (registry is not None and executor.in_process) \
            else execute_task
        self.progress, self.interval = progress, interval
        self.done: set[str] = set()
        self.n_new = 0
        self.elapsed = 0.0

    def run(self, reg: Registry) -> None:
        """Lock, prepare, run and write; a failure before the first new record restores the
        directory (:class:`~arbiter_core.experiments.output.OutputSnapshot`)."""
        snapshot = OutputSnapshot(self.out)
        lock = OutputLock(self.out)
        try:
            make_output_dir(self.out)
            lock.acquire()
            records = prepare_output(self.exp, self.out, force=self.force,
                                     provenance=collect_provenance(self.exp, reg))
            for one in _experiments(self.exp):
                reg.notify("arbiter_experiment_start", experiment=one)
            self.done = {r["run_id"] for r in records}
            started = time.perf_counter()
            self.write_all(records)
            self.elapsed = time.perf_counter() - started
        except BaseException:
            if self.n_new == 0:
                snapshot.restore()
            raise
        finally:
            lock.release()

    def write_all(self, records: list[dict[str, Any]]) -> None:
        """Run every task the plan holds and ``runs.jsonl`` does not, a batch at a time,
        planning again once a pass is done (a stage choosing its best system can start then)."""
        plan = Plan(self.exp)
        bar = make_progress(self.exp.total_runs, len(self.done), self.progress, interval=self.interval)
        finished = False
        try:
            with RunWriter(self.out, self.done) as writer:
                while True:
                    ran = False
                    for batch in batches(t for t in plan.tasks(records) if t.run_id not in self.done):
                        ran = True
                        self.write_batch(batch, writer, records, bar)
                    if not ran:
                        if plan.complete(records):
                            break
                        raise RuntimeError("experiment planning is stuck: a stage waits for runs that cannot start")
            finished = True
        finally:
            bar.close(finished)

    def write_batch(self, batch: list[RunTask], writer: RunWriter, records: list[dict[str, Any]], bar: Any) -> None:
        try:
            for result in self.executor.map_unordered(self.fn, batch, [t.run_id for t in batch]):
                if writer.write(result):
                    record = writer.last
                    records.append(record)
                    self.done.add(record["run_id"])
                    self.n_new += 1
                    bar.update(1)
        except RunError as exc:
            if not self.done:
                raise
            raise RunError(f"{exc}; the {len(self.done)} finished runs are kept in {self.out / RUNS_FILE}, "
                           f"and rerunning the same command resumes from them") from exc
