"""The ``arbiter`` parser, generated from the command modules, and :func:`main`.

Each command is a module of this package with ``NAME``, ``HELP``, ``add_arguments(parser)``
and ``run(args) -> exit code`` (its docstring says what it does); plugins add theirs through
the ``arbiter_add_commands`` hook (:mod:`arbiter_core.cli.extensions`). Exit codes: 0 success,
2 bad input (a bad config, name, value or file), 1 anything else; an error is one line on
stderr, ``arbiter CMD: error: ...`` (``ARBITER_DEBUG=1`` shows the traceback).
``ARBITER_DISABLE_PLUGIN_AUTOLOAD=1`` loads no third-party plugin.
"""
from __future__ import annotations

import argparse
import os
import sys
import warnings
from types import ModuleType

import yaml

from arbiter_core import __version__, kernels
from arbiter_core.cli import analyze, bench, compare, plugins, render, replay, report, run, validate
from arbiter_core.cli.extensions import CommandHost, bind, plugin_commands
from arbiter_core.cli.options import PROG, Parser
from arbiter_core.errors import ArbiterInputError, PluginError, RunError, one_line
from arbiter_core.registry import get_registry

#: The built-in commands, in the order ``arbiter --help`` lists them (the plugins' follow).
COMMANDS: tuple[ModuleType, ...] = (plugins, render, validate, run, report, analyze, replay, compare, bench)


def all_commands() -> list:
    """The built-in commands and then those the plugins add (``arbiter_add_commands``)."""
    return [*COMMANDS, *plugin_commands(get_registry(), [c.NAME for c in COMMANDS])]


def build_parser() -> argparse.ArgumentParser:
    """The whole command line: one subparser per command of :func:`all_commands`."""
    p = Parser(prog=PROG, description="Idiotypic and probabilistic behaviour arbitration: "
               "plugins, worlds and the paper's experiments.",
               epilog="Exit codes: 0 success, 2 bad input, 1 anything else. 'arbiter CMD --help' for a command.")
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)
    host = CommandHost()
    for command in all_commands():
        s = sub.add_parser(command.NAME, help=command.HELP, description=(command.run.__doc__ or "").strip())
        command.add_arguments(s)
        s.set_defaults(func=command.run if command in COMMANDS else bind(command, host))
    return p


def usage() -> str:
    """The full usage text: the top-level help and every command's, as the parser prints them."""
    parser = build_parser()
    choices = parser._subparsers._group_actions[0].choices  # argparse keeps the subparsers here
    return "\n".join([parser.format_help(), *(choices[name].format_help() for name in choices)])


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings (e.g. notes from a Stage import) as one line each, without source lines."""
    print(f"{PROG}: warning: {one_line(message)}", file=sys.stderr if file is None else file)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    debug = os.environ.get("ARBITER_DEBUG", "") not in ("", "0")
    if not debug:
        warnings.showwarning = show_warning
    try:
        parser = build_parser()
    except PluginError as exc:
        if debug:
            raise
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return 1
    args = parser.parse_args(argv)
    prefix = f"{PROG} {args.command}"
    try:
        kernels.check()
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"{prefix}: interrupted", file=sys.stderr)
        return 130
    except (ArbiterInputError, yaml.YAMLError) as exc:
        if debug:
            raise
        print(f"{prefix}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 1
    except RunError as exc:
        if debug:
            raise
        print(f"{prefix}: error: {one_line(exc)}", file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001 - one line unless ARBITER_DEBUG
        if debug:
            raise
        print(f"{prefix}: error: {type(exc).__name__}: {one_line(exc)}", file=sys.stderr)
        return 1
