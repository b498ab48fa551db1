"""The ``arbiter`` command line: commands, exit codes, one-line errors, nothing written on bad input,
and a run killed with SIGKILL that resumes without losing anything."""
from __future__ import annotations

import re

import json
import subprocess
import sys

import pytest

import experiment_fakes as fakes
from arbiter_core.cli import app as cli
from arbiter_core.cli import bench as bench_command
from arbiter_core.experiments import RUNS_FILE, read_runs


def run_cli(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def write(tmp_path, text, name="exp.yaml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def assert_one_line_error(err: str, *parts: str):
    assert re.match(r"arbiter [a-z]+: error: ", err), err   # one prefix: arbiter CMD: error:
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for part in parts:
        assert part in err, err


# -- plugins, validate, run, report ---------------------------------------------------------

def test_plugins_lists_components_by_kind_with_their_plugin(capsys):
    code, out, _ = run_cli(capsys, "plugins")
    assert code == 0
    lines = out.splitlines()
    assert "arbiter:" in lines and "executor:" in lines
    assert any(line.split()[:2] == ["idiotypic", "idiotypic"] for line in lines)
    assert any(line.split()[:2] == ["local", "executors"] for line in lines)
    assert any(line.split()[:2] == ["dask", "executors"] for line in lines)
    code, out, _ = run_cli(capsys, "plugins", "--json")
    rows = json.loads(out)
    assert {"kind": "executor", "name": "local"}.items() <= next(r for r in rows if r["name"] == "local").items()


def test_plugins_shows_whole_first_sentences(capsys):
    code, out, _ = run_cli(capsys, "plugins")
    line = next(row for row in out.splitlines() if row.split()[:1] == ["track-blobs"])
    assert line.endswith("turning toward the tracked (largest) marker's bearing; "
                         "straight ahead when no marker is in view, or when the robot runs without its camera."), line
    memory = next(row for row in out.splitlines() if row.split()[:2] == ["memory", "memory"])
    assert memory.endswith("Alpha by S1 (Eq. 6), or an alternative drawn by S1, use-memory and similarity."), memory


def test_validate_runs_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = write(tmp_path, fakes.CONFIG)
    code, out, err = run_cli(capsys, "validate", str(cfg))
    assert code == 0, err
    assert "ok: experiment 'tiny', 20 runs in 2 stages" in out
    assert "best of {FR1, FR2} in s1 by F" in out
    assert not (tmp_path / "results").exists()


def test_run_then_report(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = write(tmp_path, fakes.CONFIG)
    code, out, err = run_cli(capsys, "run", str(cfg), "--workers", "1")
    assert code == 0, err
    out_dir = tmp_path / "results" / "exp"  # default: results/<config stem>
    assert len(read_runs(out_dir / RUNS_FILE)) == 20
    assert "Table 5" in out and "Table 6" in out and "| s1 | fake-line | I_D |" in out
    assert "20 runs done" in err
    code, out2, err = run_cli(capsys, "report", str(out_dir), "--no-plots")
    assert code == 0, err
    assert "| s1 | fake-line | FR1 |" in out2
    # a second run resumes: nothing to do
    code, _, err = run_cli(capsys, "run", str(cfg), "--workers", "1", "--no-report")
    assert code == 0 and "0 runs done" in err and "20 already" in err


def test_run_refuses_a_changed_config_unless_forced(capsys, tmp_path):
    out_dir = tmp_path / "out"
    cfg = write(tmp_path, fakes.CONFIG)
    assert run_cli(capsys, "run", str(cfg), "--out", str(out_dir), "--workers", "1", "--no-report")[0] == 0
    old_seeds = {r["seed"] for r in read_runs(out_dir / RUNS_FILE)}
    cfg2 = write(tmp_path, fakes.CONFIG.replace("seed: 7", "seed: 9"), "exp2.yaml")
    code, _, err = run_cli(capsys, "run", str(cfg2), "--out", str(out_dir), "--workers", "1", "--no-report")
    assert code == 2
    assert_one_line_error(err, "different configuration (seed: 7 -> 9)", "--force")
    code, _, err = run_cli(capsys, "run", str(cfg2), "--out", str(out_dir), "--workers", "1", "--no-report", "--force")
    assert code == 0, err
    new = read_runs(out_dir / RUNS_FILE)
    assert len(new) == 20 and {r["seed"] for r in new}.isdisjoint(old_seeds)


# -- bad input: exit 2, one line, nothing written ------------------------------------------------

BAD = [
    ("yaml syntax", fakes.CONFIG.replace("runs: {D1: 2, D2: 2}", "runs: {D1: 2, D2: 2"), ["exp.yaml:", "YAML syntax error"]),
    ("unknown key", fakes.CONFIG.replace("time_limit: 30", "time_limt: 30"),
     ["exp.yaml:5:1: time_limt: unknown key 'time_limt'; did you mean 'time_limit'?"]),
    ("wrong type", fakes.CONFIG.replace("time_limit: 30", "time_limit: soon"), ["time_limit: expected a finite number"]),
    ("out of range", fakes.CONFIG.replace("{p: 0.2}", "{p: 1.2}"), ["systems.FR1.params: p: expected a number in [0, 1]"]),
    ("unknown world", fakes.CONFIG.replace("world: fake-line\n    world_options", "world: fake-lane\n    world_options"),
     ["stages[1].world: unknown world 'fake-lane'"]),
    ("unknown system", fakes.CONFIG.replace("[I_D, FR1, FR2]", "[I_D, FR1, R2]"), ["unknown system 'R2'"]),
    ("unknown arbiter", fakes.CONFIG.replace("arbiter: idiotypic", "arbiter: idiotipic"),
     ["unknown arbiter 'idiotipic'; did you mean 'idiotypic'?"]),
    ("unknown paratope", fakes.CONFIG.replace("{D1: 2, D3: 2}", "{D1: 2, D5: 2}"), ["stages[1].runs.D5: unknown paratope 'D5'"]),
    ("paratope shape", fakes.CONFIG.replace("systems:\n", "paratopes: {P: p.csv}\nsystems:\n", 1).replace(
        "{D1: 2, D3: 2}", "{P: 1}"), ["paratopes.P:", "expected a 16 x 8 matrix", "got 16 x 7"]),
    ("paratope range", fakes.CONFIG.replace("systems:\n", "paratopes: {Q: q.csv}\nsystems:\n", 1).replace(
        "{D1: 2, D3: 2}", "{Q: 1}"), ["paratopes.Q:", "expected values in [0, 1]"]),
]


@pytest.mark.parametrize("command", ["run", "validate"])
@pytest.mark.parametrize("label,text,parts", BAD, ids=[b[0] for b in BAD])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(capsys, tmp_path, monkeypatch, command, label, text, parts):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.csv").write_text("\n".join([",".join(["0.6"] * 7)] * 16))
    (tmp_path / "q.csv").write_text("\n".join([",".join(["0.6"] * 8)] * 15 + [",".join(["-0.1"] * 8)]))
    cfg = write(tmp_path, text)
    args = [command, str(cfg)] + (["--out", str(tmp_path / "out")] if command == "run" else [])
    code, out, err = run_cli(capsys, *args)
    assert code == 2
    assert_one_line_error(err, *parts)
    assert not (tmp_path / "out").exists() and not (tmp_path / "results").exists()


def test_missing_config_and_bad_options(capsys, tmp_path):
    code, _, err = run_cli(capsys, "validate", str(tmp_path / "none.yaml"))
    assert code == 2
    assert_one_line_error(err, "none.yaml: file not found")
    with pytest.raises(SystemExit) as info:
        cli.main(["run", "x.yaml", "--workers", "0"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "expected a positive integer" in err
    with pytest.raises(SystemExit) as info:
        cli.main(["frobnicate"])
    assert info.value.code == 2


def test_dask_without_a_scheduler_is_bad_input(capsys, tmp_path):
    cfg = write(tmp_path, fakes.CONFIG)
    code, _, err = run_cli(capsys, "run", str(cfg), "--out", str(tmp_path / "out"), "--executor", "dask")
    assert code == 2
    assert_one_line_error(err, "needs a scheduler address")
    assert not (tmp_path / "out").exists()
    code, _, err = run_cli(capsys, "run", str(cfg), "--out", str(tmp_path / "out"), "--executor", "locl")
    assert code == 2
    assert_one_line_error(err, "unknown executor 'locl'; did you mean 'local'?")


def test_report_of_a_missing_directory(capsys, tmp_path):
    code, _, err = run_cli(capsys, "report", str(tmp_path / "nothing"))
    assert code == 2
    assert_one_line_error(err, "no such directory")
    (tmp_path / "empty").mkdir()
    code, _, err = run_cli(capsys, "report", str(tmp_path / "empty"))
    assert code == 2
    assert_one_line_error(err, "no runs.jsonl")


def test_other_failures_exit_1_and_debug_shows_the_traceback(capsys, tmp_path, monkeypatch):
    import arbiter_core.cli.run as ex

    def broken(*a, **k):
        raise RuntimeError("disk on fire\nsecond line")

    monkeypatch.setattr(ex, "run_experiment", broken)
    cfg = write(tmp_path, fakes.CONFIG)
    code, _, err = run_cli(capsys, "run", str(cfg), "--out", str(tmp_path / "out"))
    assert code == 1
    assert_one_line_error(err, "RuntimeError: disk on fire second line")
    monkeypatch.setenv("ARBITER_DEBUG", "1")
    with pytest.raises(RuntimeError):
        cli.main(["run", str(cfg), "--out", str(tmp_path / "out")])


def test_render(capsys, tmp_path):
    from arbiter_core.registry import get_registry
    worlds = get_registry().names("world")
    out = tmp_path / "map.png"
    code, stdout, err = run_cli(capsys, "render", worlds[0], "-o", str(out))
    assert code == 0, err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, _, err = run_cli(capsys, "render", "no-such-world", "-o", str(out))
    assert code == 2
    assert_one_line_error(err, "unknown world 'no-such-world'")


def test_bench_prints_each_benchmarks_json(capsys, tmp_path, monkeypatch):
    (tmp_path / "b1.py").write_text("import json; print(json.dumps({'benchmark': 'b1', 'value': 1}))\n")
    (tmp_path / "b2.py").write_text("raise SystemExit('broken bench')\n")
    monkeypatch.setattr(bench_command, "BENCHMARKS", tmp_path)
    code, out, _ = run_cli(capsys, "bench")
    rows = [json.loads(line) for line in out.splitlines()]
    assert rows[0] == {"benchmark": "b1", "value": 1}
    assert rows[1] == {"benchmark": "b2.py", "error": "broken bench"}
    assert code == 1
    monkeypatch.setattr(bench_command, "BENCHMARKS", tmp_path / "absent")
    code, _, err = run_cli(capsys, "bench")
    assert code == 2 and "no benchmarks: " in err and "source checkout" in err


# -- SIGKILL mid-experiment ---------------------------------------------------------------------------

def test_console_script_exit_codes(tmp_path):
    cfg = write(tmp_path, fakes.CONFIG.replace("seed: 7", "seed: [7]"))
    proc = subprocess.run([sys.executable, "-m", "arbiter_core.cli", "validate", str(cfg)],
                          capture_output=True, text=True, env=fakes.cli_env(), timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "seed: expected an integer, got a list" in proc.stderr


@pytest.mark.slow
def test_sigkill_mid_experiment_loses_nothing_written(tmp_path):
    cfg = write(tmp_path, fakes.slowed(fakes.CONFIG, 0.003))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "arbiter_core.cli", "run", str(cfg), "--out", str(out), "--workers", "2", "--no-report"]
    fakes.kill_run_after(cmd, out, 4)
    written = read_runs(out / RUNS_FILE)
    assert 4 <= len(written) < 20
    survivors = {r["run_id"]: r for r in written}
    for r in written:
        assert (out / r["trace"]).is_file()
    done = subprocess.run(cmd, env=fakes.cli_env(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    final = read_runs(out / RUNS_FILE)
    lines = (out / RUNS_FILE).read_text().splitlines()
    assert len(lines) == len(final) == 20  # nothing lost, nothing duplicated
    by_id = {r["run_id"]: r for r in final}
    for rid, r in survivors.items():
        assert by_id[rid] == r  # what was written before the kill is kept as it was
    # and the outcomes are those of an uninterrupted run
    ref = tmp_path / "ref"
    subprocess.run([sys.executable, "-m", "arbiter_core.cli", "run", str(write(tmp_path, fakes.CONFIG, "fast.yaml")),
                    "--out", str(ref), "--workers", "1", "--no-report"], env=fakes.cli_env(), check=True, capture_output=True)
    expect = {r["run_id"]: (r["T"], r["stalls"]) for r in read_runs(ref / RUNS_FILE)}
    assert {k: (v["T"], v["stalls"]) for k, v in by_id.items()} == expect
