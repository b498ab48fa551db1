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
"""
from __future__ import annotations

from typing import Any

import pluggy

PROJECT = "arbiter"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def arbiter_register(register: Any) -> None:
    """Add your components to ``register``. Called once per process, when the
    registry is first built.

    ``register.add_arbiter(cls)``, ``add_antibody(cls)``, ``add_detector(cls)``,
    ``add_sensor(cls)``, ``add_reinforcer(cls)`` and ``add_executor(cls)`` take a
    class with a class-level ``name``; ``add_robot(spec)`` takes a
    :class:`~arbiter_core.RobotSpec`; ``add_world(name, factory)`` takes a callable
    returning a :class:`~arbiter_core.protocols.Simulation`,
    ``add_world_format(suffix, loader)`` a callable ``loader(path, **options)`` for
    world files ending in ``suffix``, and ``add_choice_rule(name, logits)`` an arbiter's
    rule for choosing alternatives, which ``arbiter analyze`` fits to a system's choices. A name another plugin already registered for
    the same kind is an error that names both plugins.

    Example::

        @hookimpl
        def arbiter_register(register):
            register.add_arbiter(SoftmaxArbiter)
    """


@hookspec
def arbiter_add_commands(commands: Any) -> None:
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
    at state ``i``); ``host.paratope(value)`` is a built-in paratope (D1, D2, D3) or a
    CSV file's matrix. Bad input is an :class:`~arbiter_core.ArbiterInputError`: the
    command line prints it as one line and exits 2.

    Example::

        @hookimpl
        def arbiter_add_commands(commands):
            commands.add(my_command_module)
    """


@hookspec
def arbiter_experiment_start(experiment: Any) -> None:
    """Called once before the first run of an experiment, in the process that
    drives it. ``experiment`` is the validated :class:`~arbiter_core.experiments.model.Experiment`
    (for a sweep: once per cell, each cell an ``Experiment`` with its ``cell``)."""


@hookspec
def arbiter_experiment_end(experiment: Any, summary: dict) -> None:
    """Called once after the last run of an experiment, with the summary that
    was written to ``summary.json``."""


@hookspec
def arbiter_episode_start(episode: Any) -> None:
    """Called at the start of every episode, after the world, robot and arbiter
    are reset and before the first iteration."""


@hookspec
def arbiter_iteration(episode: Any, record: Any) -> None:
    """Called after every iteration with what happened in it: the presentation,
    alpha, the chosen antibody, tau, the pose, collisions and concentrations."""


@hookspec
def arbiter_episode_end(episode: Any, result: Any) -> None:
    """Called when an episode ends (completed or out of time) with its result."""
