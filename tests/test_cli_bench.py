"""``arbiter bench`` as a user runs it (a real subprocess): JSON lines on stdout whatever the
benchmarks print, and ``--peer`` refused before anything runs when IR-SIM is missing."""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest


def bench(*argv, cwd):
    env = dict(os.environ)
    env.pop("ARBITER_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "arbiter_core.cli", "bench", *argv],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=120)


def test_bench_stdout_is_json_lines(tmp_path):
    d = tmp_path / "benches"
    d.mkdir()
    (d / "a_pretty.py").write_text(
        "import json\nprint(json.dumps({'results': [{'world': 'M1', 'us': 24.5}], 'n': 2}, indent=1))\n")
    (d / "b_lines.py").write_text(
        "import json\nfor w in ('M1', 'M2'):\n    print(json.dumps({'benchmark': 'tour', 'world': w}))\n")
    (d / "c_text.py").write_text("print('median 4 us')\n")
    (d / "d_broken.py").write_text("raise SystemExit('no data')\n")
    (d / "_helper.py").write_text("raise SystemExit('helpers are not benchmarks')\n")
    proc = bench("--dir", str(d), cwd=tmp_path)
    lines = proc.stdout.splitlines()
    rows = [json.loads(line) for line in lines]
    assert rows == [
        {"benchmark": "a_pretty.py", "results": [{"world": "M1", "us": 24.5}], "n": 2},
        {"benchmark": "tour", "world": "M1"},
        {"benchmark": "tour", "world": "M2"},
        {"benchmark": "c_text.py", "error": "printed something that is not JSON: 'median 4 us'"},
        {"benchmark": "d_broken.py", "error": "no data"},
    ]
    assert proc.returncode == 1 and proc.stderr == ""


def test_bench_dir_must_exist(tmp_path):
    proc = bench("--dir", str(tmp_path / "missing"), cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == f"arbiter bench: error: bench --dir {tmp_path / 'missing'}: not a directory\n"


@pytest.mark.skipif(importlib.util.find_spec("irsim") is not None, reason="IR-SIM is installed here")
def test_bench_peer_without_irsim_fails_before_running_anything(tmp_path):
    d = tmp_path / "benches"
    d.mkdir()
    marker = tmp_path / "ran"
    (d / "b.py").write_text(f"open({str(marker)!r}, 'w').write('x')\nprint('{{}}')\n")
    proc = bench("--peer", "--dir", str(d), cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == "arbiter bench: error: bench --peer needs IR-SIM, which is not installed: pip install ir-sim==2.12.0\n"
    assert not marker.exists()


BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.mark.parametrize("script, argv", [
    ("bench_probabilistic.py", ["--repeat", "1", "--number", "1", "--limit", "1e9"]),
    ("maze_tour.py", ["--worlds", "M1", "--seeds", "1"]),
    ("scan_bench.py", ["--worlds", "M1", "--poses", "1", "--number", "1", "--repeat", "1", "--warmup", "0"]),
])
def test_project_benchmarks_print_one_json_line(script, argv):
    proc = subprocess.run([sys.executable, str(BENCHMARKS / script), *argv],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 1 and isinstance(json.loads(lines[0]), dict)


def test_bench_stops_a_script_at_its_timeout_and_runs_the_next(tmp_path):
    d = tmp_path / "benches"
    d.mkdir()
    (d / "a_hangs.py").write_text("import time\ntime.sleep(60)\n")
    (d / "b_quick.py").write_text("print('{\"ok\": 1}')\n")
    proc = bench("--dir", str(d), "--timeout", "0.5", cwd=tmp_path)
    assert [json.loads(line) for line in proc.stdout.splitlines()] == [
        {"benchmark": "a_hangs.py", "error": "stopped after --timeout 0.5 s"},
        {"benchmark": "b_quick.py", "ok": 1},
    ]
    assert proc.returncode == 1


@pytest.mark.parametrize("value", ["0", "-1", "inf", "soon"])
def test_bench_timeout_must_be_positive_seconds(tmp_path, value):
    proc = bench("--dir", str(tmp_path), "--timeout", value, cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert "argument --timeout: expected a number of seconds > 0, got" in proc.stderr
    assert len(proc.stderr.splitlines()) == 1
