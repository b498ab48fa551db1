"""A run killed by SIGTERM or SIGKILL to its main process alone (not its process group)
leaves no worker and no lock behind: its worker processes end with it, and a resume
started at once takes the directory over and finishes every run exactly once."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import experiment_fakes as fakes
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments.output import LOCK_FILE, RUNS_FILE, OutputLock, read_runs


def _children(pid: int) -> set[int]:
    kids = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                kids.add(int(entry.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _kill_main_after(cmd, out: Path, records: int, sig: int) -> set[int]:
    """Start ``cmd``, and once ``out`` holds ``records`` runs send ``sig`` to its main pid
    (read from the lock file); return the pids of its worker processes at that moment."""
    proc = subprocess.Popen(cmd, env=fakes.cli_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        deadline = time.time() + 60
        while not (out / RUNS_FILE).exists() or len(read_runs(out / RUNS_FILE)) < records:
            if proc.poll() is not None:
                pytest.fail(f"finished before it could be killed: {proc.stderr.read()}")
            assert time.time() < deadline, "too slow to get killed"
            time.sleep(0.005)
        main = int((out / LOCK_FILE).read_text().split()[0])
        assert main == proc.pid
        workers = _children(main)
        os.kill(main, sig)
        proc.wait(10)
        return workers
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.stderr.close()


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_killing_the_main_process_leaves_nothing_that_blocks_the_resume(tmp_path, sig):
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(fakes.slowed(fakes.CONFIG, 0.003), encoding="utf-8")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "arbiter_core.cli", "run", str(cfg), "--out", str(out), "--workers", "2",
           "--no-report"]
    workers = _kill_main_after(cmd, out, 3, sig)
    assert len(workers) >= 2
    deadline = time.time() + 5
    while any(_alive(w) for w in workers) and time.time() < deadline:
        time.sleep(0.02)
    assert not any(_alive(w) for w in workers), "worker processes outlived their killed parent"
    started = time.time()
    done = subprocess.run(cmd, env=fakes.cli_env(), capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "in use by another" not in done.stderr
    assert time.time() - started < 10
    lines = (out / RUNS_FILE).read_text().splitlines()
    ids = [line.split('"run_id":"', 1)[1].split('"', 1)[0] for line in lines]
    assert len(ids) == len(set(ids)) == 20  # every run exactly once


def test_a_forked_child_does_not_hold_the_output_lock(tmp_path):
    with OutputLock(tmp_path):
        ready, tell = os.pipe()
        pid = os.fork()
        if pid == 0:  # a worker forked while the lock is held, still alive after its parent lets go
            os.write(tell, b"1")
            time.sleep(5)
            os._exit(0)
        os.read(ready, 1)  # the child is running
        os.close(ready)
        os.close(tell)
    try:
        with OutputLock(tmp_path):
            taken = True
    except ArbiterInputError:
        taken = False
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    assert taken


def test_a_worker_ends_when_its_parent_ends():
    code = ("import os, sys, time\n"
            "from arbiter_executors.lifetime import die_with_parent\n"
            "pid = os.fork()\n"
            "if pid == 0:\n"
            "    die_with_parent()\n"
            "    time.sleep(30)\n"
            "    os._exit(0)\n"
            "print(pid, flush=True)\n"
            "time.sleep(0.5)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    child = int(proc.stdout.split()[0])
    deadline = time.time() + 5
    while _alive(child) and time.time() < deadline:
        time.sleep(0.02)
    assert not _alive(child)


@pytest.mark.slow
def test_a_run_on_dask_killed_with_sigkill_resumes_at_once(tmp_path):
    distributed = pytest.importorskip("distributed")
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(fakes.slowed(fakes.CONFIG, 0.003), encoding="utf-8")
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None,
                                  host="127.0.0.1", protocol="tcp://", silence_logs=50) as cluster:
        cmd = [sys.executable, "-m", "arbiter_core.cli", "run", str(cfg), "--out", str(out),
               "--scheduler", cluster.scheduler_address, "--no-report"]
        _kill_main_after(cmd, out, 3, signal.SIGKILL)
        started = time.time()
        done = subprocess.run(cmd, env=fakes.cli_env(), capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr
        assert time.time() - started < 10
    ids = [line.split('"run_id":"', 1)[1].split('"', 1)[0] for line in (out / RUNS_FILE).read_text().splitlines()]
    assert len(ids) == len(set(ids)) == 20
