"""The hooks a plugin can implement: this module is the plugin author's guide.

A plugin is any module or object with functions marked ``@arbiter_core.hookimpl``
and named after a hook below; make it discoverable with an entry point in group
``arbiter`` of your distribution::

    [project.entry-points.arbiter]
    my_plugin = "my_package.plugin"

A misspelt hook name (``arbiter_registr``) is an error when the plugin loads.
Every hook is called with keyword arguments; implement only the arguments you
need, in any order (pluggy matches them by name).

Registration
    :func:`arbiter_register` adds components of every kind to the registry.

Commands
    :func:`arbiter_add_commands` adds subcommands to the ``arbiter`` command line.

Observation
    The ``arbiter_experiment_*``, ``arbiter_episode_*`` and ``arbiter_iteration``
    hooks see an experiment as it runs, without touching the core: a logging or
    live-plotting plugin implements them. They run in the process that runs the
    episode (a worker process with the local or Dask executor, which loads the same
    entry points). They must not change what they are given.

    They are called through pluggy, so everything pluggy offers works: ``tryfirst``
    and ``trylast`` order the implementations, and a wrapper
    (``@hookimpl(wrapper=True)``, a generator that yields once) runs around all the
    others, e.g. to time them. An implementation that raises stops the run with a
    :class:`~arbiter_core.PluginError` naming its plugin.
"""
from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import pluggy

from .catalog import Registry
from .records import EpisodeInfo, EpisodeResult, IterationRecord

PROJECT = "arbiter"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@runtime_checkable
class ExperimentInfo(Protocol):
    """What the experiment hooks may read of the validated experiment they are given
    (an :class:`arbiter_core.experiments.model.Experiment`, from a layer above the core,
    so described here by the attributes an observer can rely on)."""

    #: The experiment's ``name``.
    name: str
    #: The config file, or None for a config given as text.
    path: Path | None
    #: The experiment's master seed.
    seed: int
    #: The registered robot every run drives.
    robot: str
    #: The sweep cell this experiment is (axis name -> value); empty outside a sweep.
    cell: dict[str, Any]

    @property
    def total_runs(self) -> int:
        """Runs planned over all stages."""


class Command(Protocol):
    """A subcommand a plugin adds: a module (or any object) with these names."""

    #: The subcommand's name (``arbiter NAME``).
    NAME: str
    #: Its line in ``arbiter --help``.
    HELP: str

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        """Add the command's arguments to its parser."""

    def run(self, args: argparse.Namespace, host: object) -> int:
        """Run the command (its docstring is its description) and return the exit code."""


@runtime_checkable
class CommandTable(Protocol):
    """What :func:`arbiter_add_commands` is given (the command line's, a layer above the core)."""

    def add(self, command: Command) -> None:
        """Add ``command``; a name already taken is an error naming both."""


@hookspec
def arbiter_register(register: Registry) -> None:
    """Add your components to ``register``. Called once per process, when the
    registry is first built.

    ``register.add_arbiter(cls)``, ``add_antibody(cls)``, ``add_detector(cls)``,
    ``add_sensor(cls)``, ``add_reinforcer(cls)`` and ``add_executor(cls)`` take a
    class with a class-level ``name``; ``add_robot(spec)`` takes a
    :class:`~arbiter_core.RobotSpec`; ``add_world(name, factory)`` takes a callable
    returning a :class:`~arbiter_core.protocols.Simulation`,
    and ``add_world_format(suffix, loader)`` a callable ``loader(path, **options)`` for
    world files ending in ``suffix``. A name another plugin already registered for the
    same kind is an error that names both plugins.

    Example::

        @hookimpl
        def arbiter_register(register):
            register.add_arbiter(SoftmaxArbiter)
    """


@hookspec
def arbiter_add_commands(commands: CommandTable) -> None:
    """Add subcommands to the ``arbiter`` command line. Called once per invocation of
    ``arbiter``, when its parser is built, after the built-in commands.

    ``commands.add(command)`` takes a module (or any object) with ``NAME`` (the
    subcommand), ``HELP`` (its line in ``arbiter --help``), ``add_arguments(parser)``
    (adds its arguments to an :mod:`argparse` parser) and ``run(args, host)`` (runs it
    and returns the exit code; its docstring is the command's description). A name a
    built-in command or another command already has is an error naming both.

    ``host`` gives a command what the layers above the core know, so that the plugin
    imports only the core: ``host.load_run(out_dir, run)`` is one recorded run of an
    ``arbiter run`` output directory (a run id, or a unique prefix or substring of one)
    as a scene: its ``record``, compact ``trace``, ``world_map``, ``robot`` and
    ``components`` (the experiment's), ``registry`` (with the experiment's plugins),
    ``antibodies``, ``antigens``, ``delta``, the number of traced iterations ``n`` and
    of states ``states`` (the end state last, where recorded), ``pose_at(i)``,
    ``time_at(i)``, ``doors_at(i)`` and ``placed(i)`` (the run's world with the robot
    at state ``i``); ``host.run_task(out_dir, run_id)`` is ``(task, "")``, the task that ran
    that run planned anew from the experiment's file, as the arguments of an
    ``Episode(**task)`` that runs it again, or ``(None, why not)``; ``host.paratope(value)`` is a built-in paratope (D1, D2,
    D3) or a CSV file's matrix. Bad input is an :class:`~arbiter_core.ArbiterInputError`: the
    command line prints it as one line and exits 2.

    Example::

        @hookimpl
        def arbiter_add_commands(commands):
            commands.add(my_command_module)
    """


@hookspec
def arbiter_experiment_start(experiment: ExperimentInfo) -> None:
    """Called once before the first run of an experiment, in the process that
    drives it. ``experiment`` is the validated :class:`~arbiter_core.experiments.model.Experiment`
    (for a sweep: once per cell, each cell an ``Experiment`` with its ``cell``)."""


@hookspec
def arbiter_experiment_end(experiment: ExperimentInfo, summary: Mapping[str, Any]) -> None:
    """Called once after the last run of an experiment, with the summary that
    was written to ``summary.json`` (JSON values)."""


@hookspec
def arbiter_episode_start(episode: EpisodeInfo) -> None:
    """Called at the start of every episode, after the world, robot and arbiter
    are reset and before the first iteration. The same ``episode`` is passed to
    the episode's other hooks."""


@hookspec
def arbiter_iteration(episode: EpisodeInfo, record: IterationRecord) -> None:
    """Called after every iteration with what happened in it: the presentation,
    alpha, the chosen antibody, tau, the pose, collisions and concentrations.
    ``record`` is the same object as the episode's trace holds."""


@hookspec
def arbiter_episode_end(episode: EpisodeInfo, result: EpisodeResult) -> None:
    """Called when an episode ends (completed or out of time) with its result."""
