"""``.ci/run`` installs the browser test's Chromium only as root or through a password-less
sudo, and otherwise goes on to the tests with a note (run with stand-in commands on PATH)."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _stub(bindir: Path, name: str, body: str) -> None:
    path = bindir / name
    path.write_text(f"#!{shutil.which('bash')}\n{body}\n")
    path.chmod(0o755)


def ci_run(tmp_path: Path, uid: int, sudo: bool) -> tuple[subprocess.CompletedProcess, list[str]]:
    """Run .ci/run where only stand-ins exist: `id -u` says ``uid``, apt-get/pip/python
    log their arguments, and sudo (if any) logs and runs the rest of its line."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    log = tmp_path / "calls"
    for tool in ("dirname", "env", "true"):
        os.symlink(shutil.which(tool), bindir / tool)
    _stub(bindir, "id", f"echo {uid}")
    for tool in ("apt-get", "pip", "python"):
        _stub(bindir, tool, f'echo "{tool} $*" >> {log}')
    if sudo:
        _stub(bindir, "sudo", f'echo "sudo $*" >> {log}\nshift\nexec "$@"')
    done = subprocess.run([shutil.which("bash"), str(ROOT / ".ci" / "run")], capture_output=True, text=True,
                          env={"PATH": str(bindir)}, timeout=30)
    return done, log.read_text().splitlines() if log.exists() else []


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_as_root_it_installs_chromium(tmp_path):
    done, calls = ci_run(tmp_path, 0, sudo=False)
    assert done.returncode == 0, done.stderr
    assert calls[:2] == ["apt-get update -qq", "apt-get install -y -qq chromium chromium-driver"]
    assert calls[2:] == ['pip install -e .[test]', "python -m pytest -q"]


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_without_root_it_uses_sudo_when_there_is_one(tmp_path):
    done, calls = ci_run(tmp_path, 1000, sudo=True)
    assert done.returncode == 0, done.stderr
    assert [c for c in calls if c.startswith("apt-get")] == ["apt-get update -qq",
                                                             "apt-get install -y -qq chromium chromium-driver"]
    assert [c for c in calls if c.startswith("sudo -n env")] == [
        "sudo -n env true", "sudo -n env apt-get update -qq",
        "sudo -n env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver"]


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_without_root_or_sudo_it_skips_the_install_with_a_note_and_runs_the_tests(tmp_path):
    done, calls = ci_run(tmp_path, 1000, sudo=False)
    assert done.returncode == 0
    assert calls == ['pip install -e .[test]', "python -m pytest -q"]
    assert done.stderr == (".ci/run: not root and no sudo: chromium and chromedriver not installed "
                           "(the browser test needs them)\n")
