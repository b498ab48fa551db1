"""The live ROS 2 nodes over DDS (cyclonedds, loopback only, a random ROS domain).

- ``latency``: ``arbiter node --use-sim-time`` pinned to one core, driven by a robot that
  this script plays: the maze simulator's Pioneer in M1 publishing ``/scan``, ``/sonar/N``,
  ``/markers``, ``/odom``, ``/tf`` and ``/clock`` at 10 Hz of wall time, moving with the
  latest ``/cmd_vel``. A step's latency is from the publication of its scan to the arrival
  of the node's command for it (median, p99, max); ``missed`` counts the steps of the
  measured window that got no command before the next scan; ``node_cpu_share`` is the
  node's CPU time over the window's wall time (its one core).
- ``sim_free``: ``arbiter sim-node M1 --rate 0``, alone (the robot standing still, every
  topic published): simulated seconds per wall second.
- ``closed_loop``: ``arbiter sim-node M1 --lockstep`` with ``arbiter node --use-sim-time``
  (I_D, D2, no noise): the whole M1 episode through DDS, simulated over wall seconds.
- ``in_process`` (the peer, same sitting): the same episode in one process, no DDS.

Prints one JSON object per part::

    python benchmarks/ros2_live.py [--steps 300] [--free-seconds 300]
"""
from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from arbiter_core import get_registry
from arbiter_core.episode import Episode
from arbiter_core.experiments import load_builtin_paratope


def live_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("CYCLONEDDS_URI", "ROS_LOCALHOST_ONLY")}
    env.update(ROS_DOMAIN_ID=str(random.SystemRandom().randint(1, 232)), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return env


def arbiter(args: list[str], env: dict[str, str], core: int | None = None) -> subprocess.Popen:
    pin = (lambda: os.sched_setaffinity(0, {core})) if core is not None else None
    return subprocess.Popen([sys.executable, "-m", "arbiter_core.cli", *args], env=env, preexec_fn=pin,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
    try:
        proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()


def latency(steps: int, rate_hz: float = 10.0) -> dict:
    """The node's scan -> /cmd_vel latency with a real-time robot at ``rate_hz``."""
    env = live_env()
    os.environ.update(env)
    from arbiter_ros2.live.graph import Graph
    from arbiter_ros2.live.sim_node import Commands, RobotPublisher
    reg = get_registry()
    spec = reg.get("robot", "pioneer3dx")
    sim = reg.open_world("M1", robot_radius=spec.radius, time_limit=1e9)
    sensors = {n: reg.create("sensor", n, **({"noise": 0.0} if n == "laser" else {})) for n in spec.sensors}
    sim.reset(seed=0)
    for s in sensors.values():
        s.reset(np.random.default_rng(0))
    core = max(os.sched_getaffinity(0))
    node = arbiter(["node", "--robot", "pioneer3dx", "--arbiter", "idiotypic", "--paratope", "D2",
                    "--use-sim-time", "--wait", "60"], env, core=core)
    graph = Graph()
    robot, commands = RobotPublisher(graph, sim, sensors), Commands(graph)
    robot.publish_static()
    period = 1.0 / rate_hz
    lat, missed, warm, cpu0, wall0 = [], 0, None, 0.0, 0.0
    t_next = time.monotonic()
    k = 0
    try:
        while len(lat) + missed < steps:
            messages = robot.read()
            robot.publish(messages)
            t_pub, before = time.monotonic(), commands.count
            t_next += period
            arrival = None
            while time.monotonic() < t_next:
                graph.wait(max(0.0, min(0.002, t_next - time.monotonic())))
                commands.take()
                if arrival is None and commands.count > before:
                    arrival = time.monotonic()
            if warm is None and commands.count > 0 and k > 20:
                warm, cpu0, wall0 = k, cpu_seconds(node.pid), time.monotonic()
            elif warm is not None:
                if arrival is None:
                    missed += 1
                else:
                    lat.append(arrival - t_pub)
            sim.step(*commands.latest)
            k += 1
            if node.poll() is not None:
                raise RuntimeError(f"the node exited: {node.stderr.read().strip()}")
        cpu = cpu_seconds(node.pid) - cpu0
        wall = time.monotonic() - wall0
    finally:
        stop(node)
        graph.close()
    ms = sorted(x * 1e3 for x in lat)
    return {"part": "latency", "rate_hz": rate_hz, "steps": steps, "node_core": core,
            "latency_median_ms": statistics.median(ms), "latency_p99_ms": ms[int(0.99 * (len(ms) - 1))],
            "latency_max_ms": ms[-1], "missed": missed, "node_cpu_share": cpu / wall}


def sim_free(seconds: float) -> dict:
    env = live_env()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "free.json"
        proc = arbiter(["sim-node", "M1", "--robot", "pioneer3dx", "--rate", "0", "--time-limit", str(seconds),
                        "--result", str(out)], env)
        proc.communicate(timeout=1800)
        r = json.loads(out.read_text())
    return {"part": "sim_free", "simulated_s": r["T"], "wall_s": r["wall_seconds"],
            "real_time_factor": r["real_time_factor"]}


def closed_loop() -> dict:
    env = live_env()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "loop.json"
        node = arbiter(["node", "--robot", "pioneer3dx", "--arbiter", "idiotypic", "--paratope", "D2",
                        "--use-sim-time", "--wait", "60"], env)
        sim = arbiter(["sim-node", "M1", "--robot", "pioneer3dx", "--lockstep", "--no-noise", "--time-limit",
                       "300", "--result", str(out)], env)
        sim.communicate(timeout=1800)
        stop(node)
        r = json.loads(out.read_text())
    return {"part": "closed_loop", "completed": r["completed"], "simulated_s": r["T"], "wall_s": r["wall_seconds"],
            "real_time_factor": r["real_time_factor"], "steps": r["steps"]}


def in_process() -> dict:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from ros2_robot import ScriptedRobot
    robot = ScriptedRobot(time_limit=300.0)
    t0 = time.perf_counter()
    res = Episode(robot, "idiotypic", load_builtin_paratope("D2"), 0, robot="pioneer3dx",
                  components={"laser": {"noise": 0.0}}).run()
    wall = time.perf_counter() - t0
    steps = round(res.T / robot.dt)
    return {"part": "in_process", "completed": res.completed, "simulated_s": res.T, "wall_s": wall,
            "real_time_factor": res.T / wall, "step_ms": wall / steps * 1e3}


def main() -> None:
    try:
        import cyclonedds.domain  # noqa: F401 - only to know whether the extra is there
    except ImportError:
        print(json.dumps({"benchmark": "ros2_live", "skipped": "cyclonedds is not installed (extra ros2-live)"}))
        return
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=300, help="measured steps of the latency part (10 Hz)")
    p.add_argument("--free-seconds", type=float, default=300.0, help="simulated seconds of the free sim-node")
    a = p.parse_args()
    load = os.getloadavg()
    for part in (in_process(), latency(a.steps), sim_free(a.free_seconds), closed_loop(), in_process()):
        print(json.dumps({"benchmark": "ros2_live", **part, "load_1min": round(load[0], 2)}), flush=True)
        load = os.getloadavg()


if __name__ == "__main__":
    main()
