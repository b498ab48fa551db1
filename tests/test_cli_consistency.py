"""The command line is one consistent thing: every command a module with a docstring,
one spelling per option, help and defaults on every flag, usage from the parser."""
from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from arbiter_core import __version__
from arbiter_core.cli import app

SUBPARSERS = app.build_parser()._subparsers._group_actions[0].choices


def test_version():
    done = subprocess.run([sys.executable, "-m", "arbiter_core.cli", "--version"], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.strip() == f"arbiter {__version__}"


@pytest.mark.parametrize("command", app.all_commands(), ids=lambda c: c.NAME)
def test_every_command_has_a_docstring_and_help(command):
    assert (command.__doc__ or "").strip() and (command.run.__doc__ or "").strip()
    assert command.HELP and SUBPARSERS[command.NAME].description == command.run.__doc__.strip()


@pytest.mark.parametrize("name", sorted(SUBPARSERS))
def test_every_flag_has_help_and_says_its_default(name):
    for action in SUBPARSERS[name]._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help, f"{name} {action.option_strings or action.dest}: no help"
        takes_value = action.option_strings and action.nargs != 0 and not isinstance(action, argparse._AppendAction) \
            and not action.required
        if takes_value:
            assert "default" in action.help, f"{name} {action.option_strings}: help does not say the default"


@pytest.mark.parametrize("name", ["run", "render", "replay"])
def test_every_output_path_is_o_or_out_with_the_old_spelling_kept(name):
    options = {s for a in SUBPARSERS[name]._actions if a.dest == "out" for s in a.option_strings}
    assert options == {"-o", "--out", "--output"}


@pytest.mark.parametrize("name", ["run", "report", "analyze"])
def test_no_plots_wherever_plots_are_written(name):
    assert any("--no-plots" in a.option_strings for a in SUBPARSERS[name]._actions)


def test_usage_is_generated_from_the_parser():
    text = app.usage()
    for command in app.all_commands():
        assert SUBPARSERS[command.NAME].format_help() in text
    assert "--no-plots" in text and "--version" in text


def test_every_error_starts_with_the_command(tmp_path):
    done = subprocess.run([sys.executable, "-m", "arbiter_core.cli", "report", str(tmp_path / "none")],
                          capture_output=True, text=True)
    assert done.returncode == 2 and done.stderr.startswith("arbiter report: error: ") and done.stderr.count("\n") == 1
    done = subprocess.run([sys.executable, "-m", "arbiter_core.cli", "render", "M1", "--dpi", "0"],
                          capture_output=True, text=True)
    assert done.returncode == 2 and done.stderr.startswith("arbiter render: error: argument --dpi")
