"""A tiny world, robot and arbiter for the experiment and CLI tests: a plugin module.

Experiment configs load it with ``plugins: [experiment_fakes]`` (the tests put
this folder on ``sys.path``/``PYTHONPATH``), so it also works in worker processes
of the local and Dask executors.

``fake-line`` is a 1-D corridor from x = 0 to ``length`` with a door every metre;
every physics step the robot bumps (a collision: it does not move) with
probability ``bump``; ``sleep`` slows each step down for the kill tests. The
``fakebot`` robot has 16 antibodies (constant speeds) and 8 antigens like the
Pioneer, so the shipped 16 x 8 paratopes fit.
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core import (AntigenDetector, Antibody, Arbiter, ArbiterInputError, Presentation,
                          Reinforcer, RobotSpec, Selection, Sensor, hookimpl)
from arbiter_core.immune import ranked, strength_of_match
from arbiter_core.doors import DoorTracker
from arbiter_core.protocols import Door, WorldMap
from arbiter_core.simstate import SimulationState

SPEEDS = [-0.15, 0.06, 0.06, 1.0, 1.0, 1.0, 0.06, 0.06, 1.0, 1.0, -0.15, 2.0, 1.0, 2.0, -0.15, -0.15]


class LineWorld(SimulationState):
    """A corridor with a door every metre (door k counts as crossed once x >= k); random bumps."""

    def __init__(self, time_limit: float = 60.0, robot_radius: float = 0.25, dt: float = 0.1,
                 length: float = 3.0, bump: float = 0.05, sleep: float = 0.0, name: str = "fake-line"):
        if not length > 0:
            raise ArbiterInputError(f"length: expected a number > 0, got {length!r}")
        if not 0 <= bump < 1:
            raise ArbiterInputError(f"bump: expected a number in [0, 1), got {bump!r}")
        self.name, self.dt, self.time_limit = name, dt, float(time_limit)
        self.length, self.bump, self.sleep, self.radius = float(length), bump, sleep, robot_radius
        self.doors = DoorTracker([[[k, 0.0], [k, 1.0]] for k in range(1, max(1, int(math.floor(length))) + 1)])
        self.reset(0)

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)
        self._x, self._y, self._th = 0.0, 0.5, 0.0
        self.reset_state()

    def step(self, v: float, omega: float) -> bool:
        if self.sleep:
            time.sleep(self.sleep)
        nx = self._x + v * self.dt
        collided = bool(self.rng.random() < self.bump) or nx < 0
        self.count_step(collided, abs(nx - self._x))
        if not collided:
            self._x = nx
            self._th = (self._th + omega * self.dt) % (2 * math.pi)
            while self.doors.crossed < min(self.n_doors, int(math.floor(self._x))):
                self.doors.close(self.doors.crossed)
        return collided

    def range_scan(self, bearings, max_range, *, offset=(0.0, 0.0)):
        return np.full(np.shape(bearings), float(max_range))

    def visible_markers(self, fov, max_range, *, offset=(0.0, 0.0)):
        return []

    def world_map(self) -> WorldMap:
        """The corridor as the robot's disc meets it: the back wall a radius behind the start."""
        L, back = self.length, -self.radius - 0.25
        lo, hi = 0.5 - max(0.5, self.radius + 0.25), 0.5 + max(0.5, self.radius + 0.25)
        walls = np.array([[[back, lo], [L + 0.5, lo]], [[back, hi], [L + 0.5, hi]], [[back, lo], [back, hi]]], float)
        doors = [Door(np.array([[k, lo], [k, hi]], float),
                      np.array([[k - .05, hi - .1], [k + .05, hi - .1], [k + .05, hi], [k - .05, hi]]))
                 for k in range(1, self.n_doors + 1)]
        return WorldMap(self.name, (back - 0.2, lo - 0.2, L + 0.7, hi + 0.2), walls, [], doors, (0.0, 0.5, 0.0),
                        self.radius)


class FakeOdo(Sensor):
    """Position and bump flag."""

    name = "fake-odo"

    def read(self, world):
        return (world.pose[0], world.collided)


class FakeDetector(AntigenDetector):
    """Antigen 3 always; 5 (stalled) after a bump; 7 near a door."""

    name = "fake-detector"
    antigens = ("left", "centre", "right", "far", "near", "stalled", "blocked", "door")
    priorities = (2, 2, 2, 0, 3, 4, 5, 1)
    stall_antigens = frozenset({5, 6})

    def detect(self, readings):
        x, bumped = readings["fake-odo"]
        pres = {3}
        if bumped:
            pres.add(5)
        if x % 1.0 > 0.7:
            pres.add(7)
        return Presentation.by_priority(pres, self.priorities)


def _antibody(i: int) -> type:
    def command(self, readings):
        return SPEEDS[i], 0.0
    return type(f"FakeAntibody{i}", (Antibody,), {"name": f"fake-ab{i}", "command": command,
                                                   "__doc__": f"Constant speed {SPEEDS[i]} m/s."})


ANTIBODIES = [_antibody(i) for i in range(16)]


class FakeReinforcer(Reinforcer):
    """+0.05 for moving forward, -0.1 otherwise."""

    name = "fake-rl"

    def score(self, before, after, presentation, outcome):
        return 0.05 if after["fake-odo"][0] > before["fake-odo"][0] else -0.1


class FakeRandomArbiter(Arbiter):
    """Alpha, or with probability p the second best."""

    name = "fake-random"

    def __init__(self, p: float = 0.2):
        if not 0 <= p <= 1:
            raise ArbiterInputError(f"p: expected a number in [0, 1], got {p!r}")
        self.p = p

    def select(self, network, presentation, rng):
        order = ranked(strength_of_match(network.paratope, presentation))
        alpha = int(order[0])
        return Selection(alpha, int(order[1]) if rng.random() < self.p else alpha)


FAKEBOT = RobotSpec("fakebot", sensors=("fake-odo",), detector="fake-detector",
                    antibodies=tuple(a.name for a in ANTIBODIES), reinforcer="fake-rl",
                    description="A test robot for the fake-line world.")


@hookimpl
def arbiter_register(register):
    register.add_world("fake-line", LineWorld, "A corridor with a door every metre (tests).")
    register.add_sensor(FakeOdo)
    register.add_detector(FakeDetector)
    for a in ANTIBODIES:
        register.add_antibody(a)
    register.add_reinforcer(FakeReinforcer)
    register.add_arbiter(FakeRandomArbiter)
    register.add_robot(FAKEBOT)


#: A small valid experiment on the fakes: 3 systems, 2 stages, 20 runs.
CONFIG = """\
name: tiny
seed: 7
robot: fakebot
plugins: [experiment_fakes]
time_limit: 30
systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
  FR1: {arbiter: fake-random, params: {p: 0.2}}
  FR2: {arbiter: fake-random, params: {p: 0.5}}
stages:
  - name: s1
    world: fake-line
    systems: [I_D, FR1, FR2]
    runs: {D1: 2, D2: 2}
  - name: s2
    world: fake-line
    world_options: {length: 2}
    systems: [I_D, {best: all, in: s1}]
    runs: {D1: 2, D3: 2}
report: {plots: false}
"""


def die_once(task):
    """For executor tests: the first call for a task with a ``marker`` path kills its
    worker process outright (as SIGKILL or an OOM kill would); later calls return."""
    marker = task.get("marker")
    if marker and not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(17)
    time.sleep(task.get("sleep", 0.0))
    return task["i"]


# -- the kill-and-resume tests' setup ----------------------------------------------------------------

TESTS = str(Path(__file__).resolve().parent)


def slowed(text: str, sleep: float) -> str:
    """A config on the fakes (such as :data:`CONFIG`) with stage s1's physics steps
    slowed down by ``sleep`` seconds each, so a run can be interrupted; the results
    are unchanged."""
    s1 = "    world: fake-line\n    systems: [I_D, FR1, FR2]"
    assert s1 in text, "expected CONFIG's stage s1"
    return text.replace(s1, f"    world: fake-line\n    world_options: {{sleep: {sleep}}}\n    systems: [I_D, FR1, FR2]")


def cli_env() -> dict[str, str]:
    """The environment for an ``arbiter`` subprocess: this folder on PYTHONPATH, no ARBITER_DEBUG."""
    env = dict(os.environ)
    env["PYTHONPATH"] = TESTS + os.pathsep + env.get("PYTHONPATH", "")
    env.pop("ARBITER_DEBUG", None)
    return env


def _count(runs_file: Path) -> int:
    from arbiter_core.experiments.output import read_runs
    return len(read_runs(runs_file)) if runs_file.exists() else 0


def kill_run_after(cmd: list[str], out: str | os.PathLike, records: int, *, within: float = 60.0) -> None:
    """Start ``cmd`` (an ``arbiter run ... --out out``) in a session of its own and
    SIGKILL it with its worker processes once ``out`` holds ``records`` finished
    runs; fails the test if it finishes first or does not get there ``within`` s."""
    import pytest
    from arbiter_core.experiments.output import RUNS_FILE
    runs_file = Path(out) / RUNS_FILE
    proc = subprocess.Popen(cmd, env=cli_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        deadline = time.time() + within
        while _count(runs_file) < records:
            if proc.poll() is not None:
                pytest.fail(f"finished before it could be killed: {proc.stderr.read()}")
            if time.time() > deadline:
                pytest.fail(f"fewer than {records} runs written within {within:g} s")
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and its worker processes
        proc.wait(10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.stderr.close()


def kill_worker_after(pid: int, out: str | os.PathLike, records: int, *, within: float = 60.0) -> tuple[Any, list]:
    """A started daemon thread that SIGKILLs the (Dask worker) process ``pid`` once
    ``out`` holds ``records`` finished runs, and the list it appends ``pid`` to then."""
    import threading
    from arbiter_core.experiments.output import RUNS_FILE
    runs_file = Path(out) / RUNS_FILE
    killed: list[int] = []

    def killer() -> None:
        deadline = time.time() + within
        while time.time() < deadline:
            if _count(runs_file) >= records:
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                return
            time.sleep(0.005)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    return thread, killed


def run_on_dask_killing_a_worker(exp: Any, out: str | os.PathLike, records: int = 3) -> bool:
    """Run ``exp`` into ``out`` on a real 2-worker ``LocalCluster`` on loopback, SIGKILLing
    one worker once ``records`` runs are recorded; whether the kill happened."""
    from distributed import Client, LocalCluster
    from arbiter_core.experiments import run_experiment
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      host="127.0.0.1", silence_logs=50) as cluster, \
            Client(cluster.scheduler_address) as client:
        pids = list(client.run(os.getpid).values())
        assert len(pids) == 2
        thread, killed = kill_worker_after(pids[0], out, records)
        run_experiment(exp, out, executor=ExecutorSettings(kind="dask", address=cluster.scheduler_address),
                       progress=False, log=lambda m: None)
        thread.join(5)
    return bool(killed)
