"""Small defects a new user met: a script's --help that wrote a directory, a failing benchmark
reported without its reason, default outputs that land untracked in the working tree."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_make_paratopes_help_prints_usage_and_writes_nothing(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "make_paratopes.py"), "--help"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: make_paratopes.py") and "outdir" in proc.stdout
    assert list(tmp_path.iterdir()) == []                 # no directory named --help
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "make_paratopes.py"), "--out", "x"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 2 and "unrecognized arguments" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_failing_benchmark_reports_why(tmp_path):
    d = tmp_path / "benches"
    d.mkdir()
    (d / "a_exit.py").write_text("import sys\nprint('half way')\nsys.exit(3)\n")
    (d / "b_killed.py").write_text("import os, signal\nos.kill(os.getpid(), signal.SIGKILL)\n")
    (d / "c_raises.py").write_text("raise ValueError('no scenario')\n")
    from arbiter_core.cli import bench
    rows = [r for script in bench.project_benchmarks(d).values() for r in bench.run_benchmark(script, [], 60.0)]
    assert rows == [
        {"benchmark": "a_exit.py", "error": "exit code 3, nothing on stderr; its last output: 'half way'"},
        {"benchmark": "b_killed.py", "error": "killed by SIGKILL, nothing on stderr"},
        {"benchmark": "c_raises.py", "error": "ValueError: no scenario"},
    ]
