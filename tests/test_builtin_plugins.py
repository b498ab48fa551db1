"""A broken built-in plugin fails the suite: it is not skipped behind the registry's warning."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from conftest import BUILT_IN, built_in_problems

ROOT = Path(__file__).resolve().parents[1]


def test_every_built_in_component_is_registered():
    assert built_in_problems() == []


def test_a_built_in_plugin_that_fails_to_import_fails_the_suite(tmp_path):
    shadow = tmp_path / "arbiter_maze"          # shadows sims/arbiter_maze on sys.path
    shadow.mkdir()
    (shadow / "__init__.py").write_text("")
    (shadow / "plugin.py").write_text("raise ImportError('a broken built-in plugin')\n")
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(ROOT / "tests" / "test_layout.py::test_the_checks_see_every_layer_and_plugin")],
                          capture_output=True, text=True, env=env, cwd=tmp_path)
    assert done.returncode == 3, done.stdout + done.stderr
    out = done.stdout + done.stderr
    assert "the built-in plugins did not load" in out and "a broken built-in plugin" in out
    assert "world M1, M2 not registered" in out and "passed" not in out


def test_the_list_names_the_kinds_of_the_registry():
    from arbiter_core.registry import KINDS
    assert set(BUILT_IN) <= set(KINDS)
