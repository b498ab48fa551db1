"""A plugin registered through a real entry point: tests/fixtures/entrypoint_plugin is pip-installed
into the test environment, discovered by a freshly built registry, used, and hidden by
ARBITER_DISABLE_PLUGIN_AUTOLOAD=1.

The checks run in a subprocess (``python -c``): a fresh interpreter has no cached
registry and no cached entry points.
"""
from __future__ import annotations

import importlib
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

FIXTURE = Path(__file__).parent / "fixtures" / "entrypoint_plugin"
DIST = "arbiter-constant-plugin"


def pip(*args, check=True):
    return subprocess.run([sys.executable, "-m", "pip", *args, "--disable-pip-version-check", "--no-input"],
                          capture_output=True, text=True, check=check, timeout=300)


@pytest.fixture(scope="session")
def installed_plugin(tmp_path_factory):
    try:
        pip("--version")
    except (subprocess.CalledProcessError, FileNotFoundError) as exc:
        pytest.skip(f"pip is not available in this environment ({exc})")
    # build from a copy, so the build leaves nothing (build/, *.egg-info) in the source tree
    src = tmp_path_factory.mktemp("entrypoint_plugin") / "src"
    shutil.copytree(FIXTURE, src, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    pip("uninstall", "-y", DIST, check=False)  # a leftover from an interrupted run
    # build isolation: pip fetches the fixture's own build requirements, so this works on any
    # setuptools the test environment has (a fresh venv's 65.5 cannot build a wheel by itself)
    done = pip("install", "--no-deps", "--quiet", str(src), check=False)
    if done.returncode != 0:
        pytest.fail(f"pip install of the fixture plugin failed:\n{done.stdout}\n{done.stderr}")
    importlib.invalidate_caches()
    try:
        yield DIST
    finally:
        pip("uninstall", "-y", DIST, check=False)
        importlib.invalidate_caches()


def run_python(code, *, disable_autoload=False):
    env = {k: v for k, v in os.environ.items() if k != "ARBITER_DISABLE_PLUGIN_AUTOLOAD"}
    if disable_autoload:
        env["ARBITER_DISABLE_PLUGIN_AUTOLOAD"] = "1"
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          env=env, timeout=120, cwd=Path(__file__).parent)
    assert done.returncode == 0, f"subprocess failed:\n{done.stdout}\n{done.stderr}"
    return json.loads(done.stdout.strip().splitlines()[-1])


DISCOVER = """
    import json
    import numpy as np
    import arbiter_core as ac
    reg = ac.get_registry()
    out = {"arbiters": reg.names("arbiter"),
           "plugins": sorted({e.plugin for e in reg.entries("arbiter")})}
    if "constant" in out["arbiters"]:
        entry = reg.entry("arbiter", "constant")
        arb = ac.create_arbiter("constant", index=2)
        net = ac.ImmuneNetwork(paratope=np.full((16, 8), 0.6), idiotope=ac.TABLE3_IDIOTOPE)
        sel = arb.select(net, ac.Presentation(presenting={3, 7}, dominant=7), rng=np.random.default_rng(0))
        ac.reinforce(net, sel, dominant=7, tau=0.1)
        out.update(plugin=entry.plugin, module=type(arb).__module__, description=entry.description,
                   alpha=sel.alpha, chosen=sel.chosen, p=net.paratope[2, 7])
        try:
            ac.create_arbiter("constant", index=-1)
        except ac.ArbiterInputError as exc:
            out["bad_param"] = str(exc)
    print(json.dumps(out))
"""


def test_installed_plugin_is_discovered_and_usable(installed_plugin):
    out = run_python(DISCOVER)
    assert "constant" in out["arbiters"] and "idiotypic" in out["arbiters"]
    assert out["plugin"] == "constant"  # the entry point's name
    assert out["module"] == "arbiter_constant_plugin.plugin"
    assert out["description"] == "Always runs the same antibody (test fixture)."
    assert (out["alpha"], out["chosen"]) == (0, 2)
    assert out["p"] == pytest.approx(0.7)
    assert out["bad_param"].startswith("index: expected a non-negative integer")


def test_disable_autoload_hides_the_installed_plugin(installed_plugin):
    out = run_python(DISCOVER, disable_autoload=True)
    assert "constant" not in out["arbiters"]
    assert "idiotypic" in out["arbiters"]  # this distribution's own entry points still load


def test_installed_plugin_passes_the_conformance_kit(installed_plugin):
    out = run_python("""
        import json
        from arbiter_core.testing import check_arbiter
        check_arbiter("constant", max_examples=25)
        check_arbiter("constant", params={"index": 5}, n=16, l=8, max_examples=10)
        print(json.dumps("ok"))
    """)
    assert out == "ok"


def test_installed_plugin_in_process_registry(installed_plugin):
    """Without a subprocess: a registry built now (not the cached process-wide one) sees it too."""
    from arbiter_core.registry import registry_from_plugins
    reg = registry_from_plugins([], entry_points=True)
    assert reg.entry("arbiter", "constant").plugin == "constant"
