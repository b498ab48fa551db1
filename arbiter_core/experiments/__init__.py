"""The experiment layer: YAML experiment files, sweeps, planning, runs and their output directory.

Modules, from the file to the runs: :mod:`.schema` (positioned YAML, typed fields),
:mod:`.model` (the validated :class:`Experiment`), :mod:`.paratopes`, :mod:`.config`
(one file's sections), :mod:`.report_keys`, :mod:`.execution` (the executor settings),
:mod:`.components` (checks against the registry), :mod:`.addressing` (dotted paths,
``--set``), :mod:`.sweep`, :mod:`.loading` (a file, its overrides, one experiment or a
sweep), :mod:`.metrics` (phi, F), :mod:`.tasks` (a run's task and record),
:mod:`.planning` (the runs, lazily), :mod:`.output` (``experiment.json``, ``runs.jsonl``,
traces, the lock), :mod:`.progress`, :mod:`.estimate` (what a plan will cost) and
:mod:`.experiment` (running).
"""
from arbiter_core.experiments.components import experiment_registry
from arbiter_core.experiments.execution import ExecutorSettings, make_executor
from arbiter_core.experiments.experiment import execute_task, run_experiment
from arbiter_core.experiments.loading import load_experiment, parse_experiment
from arbiter_core.experiments.model import BestOf, Experiment, StageSpec, SystemSpec
from arbiter_core.experiments.output import RUNS_FILE, RunWriter, read_runs
from arbiter_core.experiments.paratopes import BUILTIN_PARATOPES, load_builtin_paratope, read_matrix
from arbiter_core.experiments.planning import Plan, derive_seed, plan, resolve_stage, run_id, stage_tasks
from arbiter_core.experiments.schema import ConfigError, parse_yaml
from arbiter_core.experiments.sweep import Sweep
from arbiter_core.experiments.tasks import RunRecord, RunResult, RunSettings, RunTask

__all__ = [
    "experiment_registry", "derive_seed", "execute_task", "plan", "resolve_stage", "run_experiment", "run_id",
    "stage_tasks", "make_executor", "ExecutorSettings", "Plan", "RunRecord", "RunResult", "RunSettings", "RunTask",
    "load_experiment", "parse_experiment", "BestOf",
    "Experiment", "StageSpec", "SystemSpec", "RUNS_FILE", "RunWriter", "read_runs", "BUILTIN_PARATOPES",
    "load_builtin_paratope", "read_matrix", "ConfigError", "parse_yaml", "Sweep",
]
