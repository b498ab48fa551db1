"""examples/plugin-template really installs: pip puts it into a temporary virtual
environment, ``arbiter plugins`` lists its arbiter, and an experiment runs it.

The venv sees the packages of the test environment (numpy, pyyaml, ... and this project's
own editable install) through a ``.pth`` file that adds this interpreter's site-packages,
not those of the base interpreter (``--system-site-packages`` would give the base's, which
a fresh venv does not share). Only the template is installed there, with build isolation
(so the venv's old setuptools is not used), so the test environment itself is never modified.
"""
from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import arbiter_core as ac

ROOT = Path(__file__).resolve().parents[1]
TEMPLATE = ROOT / "examples" / "plugin-template"
CONFIG = TEMPLATE / "softmax-vs-idiotypic.yaml"

# what the console script `arbiter` does, run by the venv's interpreter
ARBITER = ("import sys; from importlib.metadata import entry_points; sys.argv[0] = 'arbiter'; "
           "sys.exit(entry_points(group='console_scripts')['arbiter'].load()())")


def _registered(kind: str, name: str) -> bool:
    return name in ac.get_registry().names(kind)


def _pip_version() -> tuple[int, ...]:
    import pip
    return tuple(int(p) for p in pip.__version__.split(".")[:2] if p.isdigit())


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    """A venv with the template installed (built from a copy, so the source tree stays clean)."""
    base = tmp_path_factory.mktemp("plugin-template")
    src = base / "src"
    shutil.copytree(TEMPLATE, src, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    env_dir = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env_dir)],
                   check=True, capture_output=True, timeout=120)
    python = env_dir / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                             check=True, capture_output=True, text=True, timeout=60).stdout.strip()
    ours = [p for p in site.getsitepackages() if Path(p).is_dir()]
    (Path(purelib) / "_arbiter_test_env.pth").write_text(
        "import site; " + "; ".join(f"site.addsitedir({p!r})" for p in ours) + "\n", encoding="utf-8")
    if _pip_version() < (22, 3):
        pytest.skip("installing into another interpreter needs pip >= 22.3 (pip --python)")
    out = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                          "--disable-pip-version-check", str(src)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, f"pip install failed:\n{out.stdout}\n{out.stderr}"
    return python


def _run(python: Path, *args: str, cwd: Path | None = None,
         pythonpath: Path | None = None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "ARBITER_DISABLE_PLUGIN_AUTOLOAD"}
    env.setdefault("MPLBACKEND", "Agg")
    if pythonpath is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(pythonpath), env.get("PYTHONPATH")]))
    return subprocess.run([str(python), *args], capture_output=True, text=True, timeout=300, cwd=cwd, env=env)


def test_the_venv_uses_this_checkout_and_the_installed_template(venv):
    out = _run(venv, "-c", "import arbiter_core, arbiter_softmax, sys; "
                           "print(arbiter_core.__file__); print(arbiter_softmax.__file__); print(sys.prefix)")
    assert out.returncode == 0, out.stderr
    core, plugin, prefix = out.stdout.splitlines()
    assert Path(core).resolve().is_relative_to(ROOT)           # the project under test, not another copy
    assert Path(plugin).resolve().is_relative_to(Path(prefix).resolve())   # installed into the venv
    assert not Path(plugin).resolve().is_relative_to(TEMPLATE)


def test_the_venv_does_not_see_the_base_interpreters_packages(venv):
    """A fresh venv: the nested venv sees this environment's site-packages, not the base's."""
    import sysconfig
    base = sysconfig.get_path("purelib", vars={"base": sys.base_prefix, "platbase": sys.base_prefix})
    ours = {str(Path(p).resolve()) for p in site.getsitepackages()}
    out = _run(venv, "-c", "import sys, json; print(json.dumps(sys.path))")
    assert out.returncode == 0, out.stderr
    seen = {str(Path(p).resolve()) for p in json.loads(out.stdout) if p}
    assert ours <= seen or not ours
    if str(Path(base).resolve()) not in ours:
        assert str(Path(base).resolve()) not in seen


def test_arbiter_plugins_lists_softmax_with_its_plugin_name(venv):
    out = _run(venv, "-c", ARBITER, "plugins")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    start = lines.index("arbiter:")
    section = []
    for line in lines[start + 1:]:
        if not line.startswith("  "):
            break
        section.append(line.split())
    rows = {fields[0]: fields[1] for fields in section}
    assert rows.get("softmax") == "arbiter-softmax", out.stdout
    assert rows.get("idiotypic") == "idiotypic"                 # the built-ins are still there

    js = _run(venv, "-c", ARBITER, "plugins", "--json")
    assert js.returncode == 0, js.stderr
    entry = next(e for e in json.loads(js.stdout) if e["kind"] == "arbiter" and e["name"] == "softmax")
    assert entry["plugin"] == "arbiter-softmax" and entry["description"].startswith("Softmax over S1")


def test_the_softmax_arbiter_meets_the_arbiter_contract():
    pytest.importorskip("hypothesis")
    from arbiter_core.testing import check_arbiter
    sys.path.insert(0, str(TEMPLATE))
    try:
        from arbiter_softmax import SoftmaxArbiter
        check_arbiter(SoftmaxArbiter, params={"temperature": 0.2}, max_examples=25)
        P = np.random.default_rng(0).uniform(0.5, 0.75, (16, 8))
        net = ac.ImmuneNetwork(P, ac.TABLE3_IDIOTOPE)
        pres = ac.Presentation({3, 7}, 7)
        s1 = ac.strength_of_match(P, pres)
        p = SoftmaxArbiter(temperature=0.1).probabilities(net, pres)
        assert p.sum() == pytest.approx(1.0) and int(np.argmax(p)) == int(np.argmax(s1))
        cold = SoftmaxArbiter(temperature=1e-4)
        rng = np.random.default_rng(1)
        assert all(cold.select(net, pres, rng).chosen == int(np.argmax(s1)) for _ in range(20))
        for bad in (0, -1, float("nan"), "warm"):
            with pytest.raises(ac.ArbiterInputError, match="temperature"):
                SoftmaxArbiter(temperature=bad)
    finally:
        sys.path.remove(str(TEMPLATE))
        for name in [m for m in sys.modules if m == "arbiter_softmax" or m.startswith("arbiter_softmax.")]:
            del sys.modules[name]


def test_the_shipped_experiment_validates(venv):
    out = _run(venv, "-c", ARBITER, "validate", str(CONFIG))
    assert out.returncode == 0, out.stderr


ROOM_PLUGIN = """\
from arbiter_core import hookimpl
from arbiter_core.testing import FakeWorld


@hookimpl
def arbiter_register(register):
    register.add_world("fake-room", lambda time_limit=60.0, robot_radius=0.25:
                       FakeWorld(time_limit=time_limit, robot_radius=robot_radius), "a round room")
"""


def test_an_experiment_runs_the_softmax_arbiter(venv, tmp_path):
    # the world is the conformance kit's round room, added through the config's `plugins:`
    # so that this test needs no maze; the arbiter comes from the installed template
    (tmp_path / "room_plugin.py").write_text(ROOM_PLUGIN, encoding="utf-8")
    config = tmp_path / "tiny.yaml"
    config.write_text(textwrap.dedent("""\
        name: tiny-softmax
        seed: 3
        robot: pioneer3dx
        time_limit: 5
        plugins: [room_plugin]
        systems:
          I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
          softmax: {arbiter: softmax, params: {temperature: 0.3}}
        stages:
          - name: room
            world: fake-room
            systems: [I_D, softmax]
            runs: {D1: 2}
        report: {plots: false, traces: false}
        """), encoding="utf-8")
    out_dir = tmp_path / "out"
    out = _run(venv, "-c", ARBITER, "run", str(config), "--out", str(out_dir), "--workers", "1", "--no-report",
               cwd=tmp_path, pythonpath=tmp_path)
    assert out.returncode == 0, out.stderr
    records = [json.loads(line) for line in (out_dir / "runs.jsonl").read_text().splitlines() if line.strip()]
    assert len(records) == 4
    assert {r["system"] for r in records} == {"I_D", "softmax"}
    soft = [r for r in records if r["system"] == "softmax"]
    assert len(soft) == 2 and all(r["arbiter"] == "softmax" for r in soft)
    assert all(r["iterations"] == 10 for r in soft)                         # 5 s of 0.5 s iterations
    assert all(r["idiotypic_difference_free"] is None for r in soft)       # it has no concentrations
    assert all(r["idiotypic_difference_free"] is not None for r in records if r["system"] == "I_D")

    # without the template installed (this test's own environment) the same config is refused
    bare = _run(Path(sys.executable), "-m", "arbiter_core.cli", "validate", str(config), cwd=tmp_path,
                pythonpath=tmp_path)
    if _registered("arbiter", "softmax"):
        pytest.skip("the softmax plugin is installed in the test environment itself")
    assert bare.returncode == 2 and "softmax" in bare.stderr, bare.stderr
