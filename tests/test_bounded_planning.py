"""Bounded planning: runs are planned one at a time (memory does not grow with the run count),
``validate`` says how many and how long at most, ``run`` refuses a plan above ``--max-runs``
in one line, and a run that fails before its first record leaves the directory as it was."""
from __future__ import annotations

import itertools

import pytest

import experiment_fakes as fakes
from arbiter_core import cli
from arbiter_core.experiments import ExecutorSettings, Plan, parse_experiment, resolve_stage, run_experiment
from arbiter_core.experiments.estimate import SECONDS_PER_ITERATION, estimate
from arbiter_core.experiments.output import LOCK_FILE, META_FILE, RUNS_FILE

HUGE = fakes.CONFIG.replace("runs: {D1: 2, D2: 2}", "runs: {D1: 100000000, D2: 6}")


def run_cli(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    return (code,) + capsys.readouterr()


def test_a_plan_of_a_hundred_million_runs_is_never_listed():
    exp = parse_experiment(HUGE)
    assert exp.total_runs == 3 * 100_000_006 + 2 * 4
    first = list(itertools.islice(Plan(exp).tasks([]), 5))   # a list of them would not fit in memory
    assert [t.replicate for t in first] == [0, 1, 2, 3, 4] and len({t.run_id for t in first}) == 5
    # the stage that chooses from the huge one waits, without listing the runs it waits for
    assert resolve_stage(exp, exp.stage("s2"), [{"run_id": first[0].run_id,
                         "stage": "s1", "system": "I_D", "T": 1.0, "stalls": 0}]) is None
    assert not Plan(exp).complete([])


def test_the_estimate_is_the_iterations_at_most_times_the_benchmark_s_figure():
    exp = parse_experiment(fakes.CONFIG)
    limit, delta = exp.limits["s1"]
    assert (limit, delta) == (30.0, 0.5) and exp.limits["s2"] == (30.0, 0.5)
    est = estimate(exp, workers=2)
    assert est.runs == 20 and est.iterations == 20 * 61
    assert est.seconds == pytest.approx(20 * 61 * SECONDS_PER_ITERATION / 2)
    assert est.line().startswith("plans 20 runs, at most 1,220 iterations: at most about ")


def test_validate_states_the_runs_and_the_time(tmp_path, capsys):
    cfg = tmp_path / "huge.yaml"
    cfg.write_text(HUGE, encoding="utf-8")
    code, out, err = run_cli(capsys, "validate", cfg)
    assert code == 0, err
    assert "plans 300,000,026 runs, at most 18,300,001,586 iterations: at most about " in out and " days on " in out


def test_run_refuses_a_plan_above_the_limit_in_one_line_and_writes_nothing(tmp_path, capsys):
    cfg = tmp_path / "huge.yaml"
    cfg.write_text(HUGE, encoding="utf-8")
    code, _, err = run_cli(capsys, "run", cfg, "--out", tmp_path / "out")
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "plans 300,000,026 runs, more than --max-runs 100,000" in err
    assert not (tmp_path / "out").exists()
    (tmp_path / "empty").mkdir()
    code, _, err = run_cli(capsys, "run", cfg, "--out", tmp_path / "empty", "--max-runs", 1000)
    assert code == 2 and "more than --max-runs 1,000" in err and not any((tmp_path / "empty").iterdir())


def _failing(monkeypatch):
    import arbiter_core.experiments.experiment as ex

    def boom(task, registry=None):
        raise RuntimeError("boom")
    monkeypatch.setattr(ex, "execute_task", boom)


def test_a_run_failing_before_its_first_record_leaves_no_directory(tmp_path, monkeypatch):
    _failing(monkeypatch)
    out = tmp_path / "new" / "out"
    with pytest.raises(RuntimeError, match="boom"):
        run_experiment(parse_experiment(fakes.CONFIG), out, executor=ExecutorSettings(workers=1), progress=False,
                       log=lambda m: None)
    assert not (tmp_path / "new").exists()


def test_a_run_failing_before_its_first_record_restores_the_directory(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / META_FILE).write_text('{"format": 1, "fingerprint": "older"}\n')   # taken over: no run finished
    before = (out / META_FILE).read_bytes()
    _failing(monkeypatch)
    with pytest.raises(RuntimeError, match="boom"):
        run_experiment(parse_experiment(fakes.CONFIG), out, executor=ExecutorSettings(workers=1), progress=False,
                       log=lambda m: None)
    assert sorted(p.name for p in out.iterdir()) == [META_FILE]
    assert (out / META_FILE).read_bytes() == before
    assert not (out / RUNS_FILE).exists() and not (out / LOCK_FILE).exists()


def test_a_task_and_its_record_are_frozen_and_cross_a_pickle():
    import dataclasses
    import pickle

    from arbiter_core.experiments import execute_task
    exp = parse_experiment(fakes.CONFIG)
    task = next(iter(Plan(exp).tasks([])))
    assert pickle.loads(pickle.dumps(task)) == task
    with pytest.raises(dataclasses.FrozenInstanceError):
        task.seed = 1
    result = execute_task(task)
    again = pickle.loads(pickle.dumps(result))
    assert again.record == result.record and again.record.as_json()["run_id"] == task.run_id
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.record.T = 0.0


def peak_memory_of_validate(cfg, cwd) -> int:
    """The peak resident memory (bytes) of a fresh ``arbiter validate CFG``: its VmHWM (that of
    its own address space; ru_maxrss would count the forking parent's)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = ("import sys\nfrom arbiter_core.cli import main\ncode = main(['validate', sys.argv[1]])\n"
            "print(next(ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM:')))\n"
            "sys.exit(code)\n")
    tests = str(Path(__file__).resolve().parent)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [tests, os.environ.get("PYTHONPATH")]))}
    proc = subprocess.run([sys.executable, "-c", code, str(cfg)], capture_output=True, text=True, timeout=300,
                          cwd=cwd, env=env)
    assert proc.returncode == 0, proc.stderr
    return int(proc.stdout.strip().splitlines()[-1]) * 1024          # in kB


def test_validate_of_a_hundred_million_runs_takes_the_memory_of_twenty(tmp_path):
    huge, small = tmp_path / "huge.yaml", tmp_path / "small.yaml"
    huge.write_text(HUGE, encoding="utf-8")
    small.write_text(fakes.CONFIG, encoding="utf-8")
    big, little = peak_memory_of_validate(huge, tmp_path), peak_memory_of_validate(small, tmp_path)
    assert big < 200 * 2 ** 20
    assert big - little < 16 * 2 ** 20
