"""The experiment layer: YAML experiment files, sweeps, planning, runs and their output directory.

Modules, from the file to the runs: :mod:`.schema` (positioned YAML, typed fields),
:mod:`.model` (the validated :class:`Experiment`), :mod:`.paratopes`, :mod:`.config`
(one file's sections), :mod:`.report_keys`, :mod:`.executors`, :mod:`.components`
(checks against the registry), :mod:`.addressing` (dotted paths, ``--set``),
:mod:`.sweep`, :mod:`.loading` (a file, its overrides, one experiment or a sweep),
:mod:`.metrics` (phi, F), :mod:`.output` (``experiment.json``, ``runs.jsonl``, traces,
the lock), :mod:`.progress` and :mod:`.experiment` (planning and running).
"""
from arbiter_core.experiments.components import experiment_registry
from arbiter_core.experiments.experiment import (derive_seed, execute_task, plan, resolve_stage, run_experiment,
                                                 run_id, stage_tasks, statistics_fields)
from arbiter_core.experiments.executors import make_executor
from arbiter_core.experiments.loading import load_experiment, parse_experiment
from arbiter_core.experiments.model import BestOf, Experiment, StageSpec, SystemSpec
from arbiter_core.experiments.output import RUNS_FILE, RunWriter, read_runs
from arbiter_core.experiments.paratopes import BUILTIN_PARATOPES, load_builtin_paratope, read_matrix
from arbiter_core.experiments.schema import ConfigError, parse_yaml
from arbiter_core.experiments.sweep import Sweep

__all__ = [
    "experiment_registry", "derive_seed", "execute_task", "plan", "resolve_stage", "run_experiment", "run_id",
    "stage_tasks", "statistics_fields", "make_executor", "load_experiment", "parse_experiment", "BestOf",
    "Experiment", "StageSpec", "SystemSpec", "RUNS_FILE", "RunWriter", "read_runs", "BUILTIN_PARATOPES",
    "load_builtin_paratope", "read_matrix", "ConfigError", "parse_yaml", "Sweep",
]
