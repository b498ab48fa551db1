"""``arbiter bench`` as a user runs it (a real subprocess): the project's own benchmarks only,
JSON lines on stdout whatever a benchmark prints, and a failure that says what failed."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from arbiter_core.cli import bench as bench_command

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def bench(*argv, cwd):
    env = dict(os.environ)
    env.pop("ARBITER_DEBUG", None)
    return subprocess.run([sys.executable, "-m", "arbiter_core.cli", "bench", *argv],
                          capture_output=True, text=True, cwd=cwd, env=env, timeout=120)


def records(folder: Path, timeout: float = 60.0, argv=()):
    return [r for script in bench_command.project_benchmarks(folder).values()
            for r in bench_command.run_benchmark(script, list(argv), timeout)]


def test_every_json_a_benchmark_prints_is_a_record_and_a_failure_says_why(tmp_path):
    (tmp_path / "a_pretty.py").write_text(
        "import json\nprint(json.dumps({'results': [{'world': 'M1', 'us': 24.5}], 'n': 2}, indent=1))\n")
    (tmp_path / "b_lines.py").write_text(
        "import json\nfor w in ('M1', 'M2'):\n    print(json.dumps({'benchmark': 'tour', 'world': w}))\n")
    (tmp_path / "c_text.py").write_text("print('median 4 us')\n")
    (tmp_path / "d_broken.py").write_text("raise SystemExit('no data')\n")
    (tmp_path / "e_silent.py").write_text("raise SystemExit(3)\n")
    (tmp_path / "_helper.py").write_text("raise SystemExit('helpers are not benchmarks')\n")
    assert records(tmp_path) == [
        {"benchmark": "a_pretty.py", "results": [{"world": "M1", "us": 24.5}], "n": 2},
        {"benchmark": "tour", "world": "M1"},
        {"benchmark": "tour", "world": "M2"},
        {"benchmark": "c_text.py", "error": "printed something that is not JSON: 'median 4 us'"},
        {"benchmark": "d_broken.py", "error": "no data"},
        {"benchmark": "e_silent.py", "error": "exit code 3, nothing on stderr"},
    ]


def test_a_benchmark_is_stopped_at_its_timeout(tmp_path):
    (tmp_path / "a_hangs.py").write_text("import time\ntime.sleep(60)\n")
    (tmp_path / "b_quick.py").write_text("import json, sys\nprint(json.dumps({'argv': sys.argv[1:]}))\n")
    assert records(tmp_path, timeout=0.5, argv=["--quick"]) == [
        {"benchmark": "a_hangs.py", "error": "stopped after --timeout 0.5 s"},
        {"benchmark": "b_quick.py", "argv": ["--quick"]},
    ]


def test_bench_runs_the_projects_benchmarks_not_the_working_directorys(tmp_path):
    foreign = tmp_path / "benchmarks"
    foreign.mkdir()
    marker = tmp_path / "ran"
    (foreign / "maze_tour.py").write_text(f"open({str(marker)!r}, 'w').write('x')\nprint('{{}}')\n")
    proc = bench("maze_tour", "--args", "--worlds M1 --seeds 1", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert not marker.exists()
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    assert len(rows) == 1 and rows[0]["benchmark"] in ("maze_tour.py", "maze_tour")


def test_bench_lists_the_projects_benchmarks(tmp_path):
    proc = bench("--list", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    names = [line.split()[0] for line in proc.stdout.splitlines()]
    assert names == sorted(p.stem for p in BENCHMARKS.glob("*.py") if not p.name.startswith("_"))
    assert all(len(line.split(None, 1)) == 2 for line in proc.stdout.splitlines()), proc.stdout


def test_an_unknown_benchmark_is_one_line_with_a_suggestion(tmp_path):
    proc = bench("kernel_speed", cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("arbiter bench: error: unknown benchmark 'kernel_speed'; "
                                  "did you mean 'kernels_speed'? available: ")
    assert len(proc.stderr.splitlines()) == 1


@pytest.mark.parametrize("value", ["0", "-1", "inf", "soon"])
def test_bench_timeout_must_be_positive_seconds(tmp_path, value):
    proc = bench("--timeout", value, cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert "argument --timeout: expected a number of seconds > 0, got" in proc.stderr
    assert len(proc.stderr.splitlines()) == 1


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
