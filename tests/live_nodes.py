"""Running the live ROS 2 nodes in tests: a random ROS domain on loopback only, and child
processes that never outlive their test."""
from __future__ import annotations

import os
import random
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest


@pytest.fixture
def ros_env(monkeypatch):
    """A random ROS domain on loopback only, for this test's processes and participants."""
    domain = random.SystemRandom().randint(1, 232)
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.delenv("CYCLONEDDS_URI", raising=False)
    monkeypatch.delenv("ROS_LOCALHOST_ONLY", raising=False)
    return domain


@dataclass
class Processes:
    """The test's child processes, their output in files; any still running at the end is killed."""

    tmp: Path
    running: list[subprocess.Popen] = field(default_factory=list)

    def start_program(self, *argv: str) -> subprocess.Popen:
        """Start ``argv`` with the test's environment (its ROS domain)."""
        stem = self.tmp / f"{Path(argv[0]).name}-{len(self.running)}"
        out, err = open(f"{stem}.out", "w+"), open(f"{stem}.err", "w+")
        proc = subprocess.Popen(list(argv), stdout=out, stderr=err, env=dict(os.environ))
        proc.out, proc.err = out, err
        self.running.append(proc)
        return proc

    def start(self, *args: str) -> subprocess.Popen:
        """Start ``arbiter ARGS`` (this interpreter's)."""
        return self.start_program(sys.executable, "-m", "arbiter_core.cli", *args)

    @staticmethod
    def finish(proc: subprocess.Popen, timeout: float) -> tuple[int, str, str]:
        """Wait for ``proc``; its exit code, stdout and stderr."""
        rc = proc.wait(timeout)
        proc.out.seek(0)
        proc.err.seek(0)
        return rc, proc.out.read(), proc.err.read()

    def stop_all(self) -> None:
        for proc in self.running:
            if proc.poll() is None:
                proc.kill()
                proc.wait(10)
            proc.out.close()
            proc.err.close()


@pytest.fixture
def procs(tmp_path):
    """Start child processes; none outlives the test."""
    p = Processes(tmp_path)
    yield p
    p.stop_all()


