"""Commands that plugins add through the ``arbiter_add_commands`` hook, and the host they run with.

A plugin imports only the core, so what a command needs from the layers above it (a
recorded run of an output directory, a paratope by name or file) comes through
:class:`CommandHost`, passed to its ``run(args, host)``
(:func:`arbiter_core.hookspecs.arbiter_add_commands` documents both).
"""
from __future__ import annotations

import argparse
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError, PluginError
from arbiter_core.experiments.paratopes import load_builtin_paratope, read_matrix
from arbiter_core.registry import Registry
from arbiter_core.views.scene import RunScene, load_run

HOOK = "arbiter_add_commands"


class CommandHost:
    """What a plugin's command gets besides its arguments (see the hook's docstring)."""

    def load_run(self, out_dir: str | os.PathLike, run: str) -> RunScene:
        """One recorded run of ``out_dir`` (a run id, or a unique prefix or substring of one)."""
        return load_run(out_dir, run)

    def paratope(self, value: str) -> np.ndarray:
        """A built-in paratope (D1, D2, D3) by name, or a CSV file's matrix."""
        if str(value).lower().endswith((".csv", ".txt")):
            return read_matrix(Path(value))
        return load_builtin_paratope(str(value))


class Commands:
    """The ``commands`` a plugin's ``arbiter_add_commands`` adds to: :meth:`add` checks each."""

    def __init__(self, taken: Iterable[str]):
        self._owner = {name: "the built-in commands" for name in taken}
        self.added: list[Any] = []

    def add(self, command: Any) -> None:
        """Add a command: an object with ``NAME``, ``HELP``, ``add_arguments(parser)`` and
        ``run(args, host)``."""
        where = getattr(command, "__name__", None) or type(command).__qualname__
        name = getattr(command, "NAME", None)
        if not isinstance(name, str) or not name or name.startswith("-"):
            raise PluginError(f"command {where}: expected a NAME (the subcommand), got {name!r}")
        for attr in ("add_arguments", "run"):
            if not callable(getattr(command, attr, None)):
                raise PluginError(f"command {name!r} ({where}): no {attr}() to call")
        if not isinstance(getattr(command, "HELP", None), str):
            raise PluginError(f"command {name!r} ({where}): expected HELP, a line for 'arbiter --help'")
        if name in self._owner:
            raise PluginError(f"duplicate command {name!r}: from {self._owner[name]} and again from {where}")
        self._owner[name] = where
        self.added.append(command)


def plugin_commands(registry: Registry, taken: Iterable[str]) -> list[Any]:
    """The commands the plugins of ``registry`` add, each checked, in the order added."""
    commands = Commands(taken)
    registry.notify(HOOK, commands=commands)
    return commands.added


def bind(command: Any, host: CommandHost) -> Callable[[argparse.Namespace], int]:
    """``command.run`` with the host, as the parser's ``func`` for it."""
    def run(args: argparse.Namespace) -> int:
        return command.run(args, host)
    run.__doc__ = command.run.__doc__
    return run
