"""Running experiments: runs.jsonl, traces, resume, refusal of a changed config,
the local and Dask executors giving the same results, workers that die."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

import experiment_fakes as fakes
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core import hookimpl
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments import (RUNS_FILE, RunWriter, experiment_registry, load_experiment, read_runs,
                                     run_experiment)
from arbiter_core.registry import registry_from_plugins
from arbiter_core.views.report import build_report

REQUIRED = {"run_id", "stage", "world", "system", "paratope", "seed", "T", "stalls", "completed",
            "iterations", "mu_rate", "idiotypic_difference_stall", "idiotypic_difference_free"}
VOLATILE = {"wall_time"}


def exp_of(tmp_path: Path, text: str = fakes.CONFIG, name: str = "exp.yaml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return load_experiment(p)


def content(out: Path) -> dict[str, dict]:
    """runs.jsonl keyed by run id, without the fields that vary between executions."""
    recs = read_runs(out / RUNS_FILE)
    assert len({r["run_id"] for r in recs}) == len(recs)
    return {r["run_id"]: {k: v for k, v in r.items() if k not in VOLATILE} for r in recs}


def lines(out: Path) -> list[str]:
    return (out / RUNS_FILE).read_text().splitlines()


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory):
    """The tiny experiment run in-process: the content every other execution must match."""
    tmp = tmp_path_factory.mktemp("ref")
    exp = exp_of(tmp)
    out = tmp / "out"
    summary = run_experiment(exp, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    return out, content(out), summary


def test_runs_jsonl_schema_and_outputs(reference_run):
    out, recs, summary = reference_run
    assert len(recs) == 20
    for r in recs.values():
        assert REQUIRED <= set(r)
        assert isinstance(r["T"], float) and isinstance(r["stalls"], int) and isinstance(r["completed"], bool)
        assert 0 <= r["mu_rate"] <= 1 and len(r["antibody_usage"]) == 16
        assert sum(r["antibody_usage"]) == r["iterations"]
        if r["system"] == "I_D":
            assert r["idiotypic_difference_stall"] == r["mu_rate_stall"]
            assert r["idiotypic_difference_free"] is not None
        else:
            assert r["idiotypic_difference_stall"] is None and r["idiotypic_difference_free"] is None
        with np.load(out / r["trace"]) as z:
            assert len(z["x"]) == r["iterations"]
            assert ("concentrations" in z.files) == (r["system"] == "I_D")
            if r["system"] == "I_D":
                assert z["concentrations"].shape == (r["iterations"], 16)
    for name in ("summary.json", "table5.md", "table5.csv", "table6.md", "table6.csv", "report.md",
                 "experiment.json"):
        assert (out / name).is_file(), name
    # stage 2 runs I_D and the best of FR1/FR2 by mean F in stage 1
    s1 = {s: v["F"] for s, v in summary["stages"][0]["systems"].items()}
    best = min(("FR1", "FR2"), key=lambda s: s1[s])
    assert {r["system"] for r in recs.values() if r["stage"] == "s2"} == {"I_D", best}
    assert [(r["stage"], r["system"]) for r in summary["table6"]] == [("s1", "FR1"), ("s1", "FR2"), ("s2", best)]
    assert json.loads((out / "summary.json").read_text())["table5"] == summary["table5"]


def test_report_rebuilds_the_same_summary(reference_run, tmp_path):
    out, _, summary = reference_run
    again = build_report(out)
    for key in ("table5", "table6", "stages"):
        assert again[key] == summary[key]


def test_local_pool_gives_the_same_content(reference_run, tmp_path):
    _, ref, _ = reference_run
    out = tmp_path / "out"
    run_experiment(exp_of(tmp_path), out, executor=ExecutorSettings(workers=2), progress=False, log=lambda m: None)
    assert content(out) == ref


def test_rerun_skips_finished_runs(reference_run, tmp_path):
    out = tmp_path / "out"
    exp = exp_of(tmp_path)
    run_experiment(exp, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    before = (out / RUNS_FILE).read_bytes()
    msgs = []
    run_experiment(exp, out, executor=ExecutorSettings(workers=1), progress=False, log=msgs.append)
    assert (out / RUNS_FILE).read_bytes() == before
    assert "0 runs done" in msgs[0] and "20 already" in msgs[0]


def test_resume_after_a_truncated_last_line(reference_run, tmp_path):
    _, ref, _ = reference_run
    out = tmp_path / "out"
    exp = exp_of(tmp_path)
    run_experiment(exp, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    full = lines(out)
    # as if killed while writing the 8th line (stage 2 not even planned yet)
    (out / RUNS_FILE).write_text("\n".join(full[:7]) + "\n" + full[7][: len(full[7]) // 2])
    assert len(read_runs(out / RUNS_FILE)) == 7
    run_experiment(exp, out, executor=ExecutorSettings(workers=2), progress=False, log=lambda m: None)
    now = lines(out)
    assert now[:7] == full[:7]
    assert all(json.loads(line) for line in now)
    assert content(out) == ref


def test_changed_config_is_refused_unless_forced(tmp_path):
    out = tmp_path / "out"
    run_experiment(exp_of(tmp_path), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    before = (out / RUNS_FILE).read_bytes()
    changed = exp_of(tmp_path, fakes.CONFIG.replace("time_limit: 30", "time_limit: 20"), "b.yaml")
    with pytest.raises(ArbiterInputError, match=r"different configuration \(time_limit: 30.0 -> 20.0\).*--force"):
        run_experiment(changed, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    assert (out / RUNS_FILE).read_bytes() == before
    run_experiment(changed, out, executor=ExecutorSettings(workers=1), force=True, progress=False, log=lambda m: None)
    recs = read_runs(out / RUNS_FILE)
    assert len(recs) == 20 and max(r["T"] for r in recs) <= 20.0
    # the executor and report options are not part of what is compared
    other = exp_of(tmp_path, fakes.CONFIG.replace("time_limit: 30", "time_limit: 20").replace(
        "report: {plots: false}", "report: {plots: false, trajectories: 1}"), "c.yaml")
    run_experiment(other, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)


def test_the_refusal_names_a_difference_that_is_one(tmp_path):
    """A sweep over results of the same file without its sweep differs by being a sweep, not by
    its top-level seed (which a sweep keeps per cell); a key one side lacks reads "absent"."""
    out = tmp_path / "out"
    run_experiment(exp_of(tmp_path), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    swept = exp_of(tmp_path, fakes.CONFIG + "sweep:\n  p: {path: systems.FR1.params.p, values: [0.2, 0.4]}\n",
                   "swept.yaml")
    with pytest.raises(ArbiterInputError) as err:
        run_experiment(swept, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    assert "different configuration (a single experiment -> a sweep of 2 cells)" in str(err.value)
    assert "null" not in str(err.value)
    more = exp_of(tmp_path, fakes.CONFIG.replace("runs: {D1: 2, D2: 2}", "runs: {D1: 2, D2: 2, D3: 1}"), "more.yaml")
    with pytest.raises(ArbiterInputError, match=r"\(stages\[0\]\.runs\.D3: absent -> 1\)|D3: absent -> "):
        run_experiment(more, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)


def test_a_runs_file_without_metadata_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / RUNS_FILE).write_text('{"run_id": "x"}\n')
    with pytest.raises(ArbiterInputError, match="no experiment.json"):
        run_experiment(exp_of(tmp_path), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)


def test_writer_writes_each_run_once(tmp_path):
    from arbiter_core.experiments import RunResult

    class Record:
        def as_json(self):
            return {"run_id": "a", "trace": None}
    with RunWriter(tmp_path) as w:
        assert w.write(RunResult(Record()))
        assert not w.write(RunResult(Record()))
    assert len(lines(tmp_path)) == 1


def test_experiment_hooks_are_called(tmp_path):
    seen = []

    class Recorder:
        @hookimpl
        def arbiter_experiment_start(self, experiment):
            seen.append(("start", experiment.name))

        @hookimpl
        def arbiter_experiment_end(self, experiment, summary):
            seen.append(("end", len(summary["table5"])))

        @hookimpl
        def arbiter_episode_end(self, episode, result):
            seen.append(("episode", episode.run_id))

    reg = registry_from_plugins([fakes, Recorder()], entry_points=True)
    exp = exp_of(tmp_path)
    run_experiment(exp, tmp_path / "out", executor=ExecutorSettings(workers=1), registry=reg, progress=False, log=lambda m: None, report=build_report)
    assert seen[0] == ("start", "tiny") and seen[-1] == ("end", 5)
    assert sorted(s[1] for s in seen if s[0] == "episode") == sorted(content(tmp_path / "out"))


def test_a_failing_run_stops_the_experiment_and_keeps_what_was_written(tmp_path, monkeypatch):
    import arbiter_core.experiments.experiment as ex
    real = ex.execute_task
    calls = []

    def flaky(task, registry=None):
        calls.append(task.run_id)
        if len(calls) == 4:
            raise RuntimeError("boom")
        return real(task, registry)

    monkeypatch.setattr(ex, "execute_task", flaky)
    with pytest.raises(RuntimeError, match="boom"):
        run_experiment(exp_of(tmp_path), tmp_path / "out", executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    assert len(read_runs(tmp_path / "out" / RUNS_FILE)) == 3


# -- executors --------------------------------------------------------------------------------

def test_local_executor_reruns_the_tasks_of_a_dead_worker(tmp_path):
    from arbiter_executors.local import LocalExecutor
    tasks = [{"i": i, "sleep": 0.05} for i in range(8)]
    tasks[3]["marker"] = str(tmp_path / "died")
    with LocalExecutor(workers=2) as ex:
        results = list(ex.map_unordered(fakes.die_once, tasks))
    assert (tmp_path / "died").exists()
    assert sorted(results) == list(range(8))


def test_local_executor_gives_up_after_repeated_deaths():
    from arbiter_executors.local import LocalExecutor
    ex = LocalExecutor(workers=2, max_restarts=1)
    with pytest.raises(RuntimeError, match="died"):
        list(ex.map_unordered(_always_die, [{"i": 0}, {"i": 1}]))


def _always_die(task):
    if task["i"] == 0:
        os._exit(3)
    return 1


def test_executor_errors_are_input_errors():
    from arbiter_executors.dask_executor import DaskExecutor
    from arbiter_executors.local import LocalExecutor
    with pytest.raises(ArbiterInputError, match="workers"):
        LocalExecutor(workers=0)
    with pytest.raises(ArbiterInputError, match="scheduler address"):
        DaskExecutor()


def test_executors_are_registered():
    reg = experiment_registry()
    assert {"local", "dask"} <= set(reg.names("executor"))
    assert reg.entry("executor", "local").plugin == "executors"


# -- Dask -------------------------------------------------------------------------------------

def test_dask_gives_the_same_content(reference_run, tmp_path):
    pytest.importorskip("distributed")
    from distributed import LocalCluster
    _, ref, _ = reference_run
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None,
                      host="127.0.0.1", protocol="tcp://") as cluster:
        out = tmp_path / "out"
        run_experiment(exp_of(tmp_path), out, executor=ExecutorSettings(kind="dask", address=cluster.scheduler_address),
                       progress=False, log=lambda m: None)
    assert content(out) == ref


@pytest.mark.slow
def test_dask_worker_killed_mid_run_loses_and_duplicates_nothing(reference_run, tmp_path, monkeypatch):
    """Real worker processes; one is SIGKILLed while running; the scheduler reruns its task."""
    pytest.importorskip("distributed")
    _, ref, _ = reference_run
    monkeypatch.setenv("PYTHONPATH", fakes.cli_env()["PYTHONPATH"])
    exp = exp_of(tmp_path, fakes.slowed(fakes.CONFIG, 0.004))
    out = tmp_path / "out"
    assert fakes.run_on_dask_killing_a_worker(exp, out), "the worker was not killed"
    got = content(out)
    assert len(lines(out)) == len(got) == 20
    # same runs and same outcomes as the reference (the slow world only sleeps)
    assert {k: (v["T"], v["stalls"]) for k, v in got.items()} == {k: (v["T"], v["stalls"]) for k, v in ref.items()}


def test_progress_bar_shows_done_and_total(tmp_path, capsys):
    run_experiment(exp_of(tmp_path), tmp_path / "out", executor=ExecutorSettings(workers=1), progress=True, log=lambda m: None)
    err = capsys.readouterr().err
    assert "20/20" in err and "run" in err


def test_no_progress_bar_off_a_terminal_but_plain_lines(tmp_path, capsys):
    run_experiment(exp_of(tmp_path), tmp_path / "out", executor=ExecutorSettings(workers=1), log=lambda m: None)
    err = capsys.readouterr().err
    assert "\r" not in err and "|" not in err                      # no bar redrawn in a log
    assert err.splitlines()[0] == "runs: 0/20 done" and err.splitlines()[-1].startswith("runs: 20/20 done")
    run_experiment(exp_of(tmp_path), tmp_path / "quiet", executor=ExecutorSettings(workers=1), log=lambda m: None,
                   progress=False)
    assert capsys.readouterr().err == ""
