"""The IR-SIM peer scenario (../shared/bench/irsim_peer.py) in the maze simulator.

Mirrors the peer's docstring exactly:

* a 20 m x 20 m square boundary (a closed polyline) and 35 rectangles 0.8 m x 0.6 m,
  centred at (2 + 3.2 i, 2 + 3.2 j) for i, j in 0..5 except (0, 0), rotated by
  (0.3 k) mod 3.14 rad (the peer's constant) where k is the rectangle's index in that order;
* one disc robot, radius 0.25 m, starting at (3.6, 3.0, 0), constant command v = 0.3 m/s,
  w = 0.5 rad/s, time step 0.1 s, collisions stop the robot;
* a 181-beam laser over 180 degrees, range 8 m, no noise, read after every step.

As the peer does: 20 warm-up steps, then ``steps`` timed steps, ``repeats`` times (a fresh
simulation each time); the figure is the median rate. Prints one JSON line:
{"sim": "arbiter_maze", "steps_per_s": median, "runs": [...], ...}.

``--fused`` steps and scans in one compiled loop through the simulator's fused part
(:mod:`arbiter_maze.fused`, what a fused episode runs) instead of from Python, one call
per step. ``--compare`` also runs the peer script (needs ``pip install ir-sim==2.12.0``, the
``irsim`` extra) right after, in the same sitting, and adds its figure and the ratio.

Usage: python benchmarks/peer_scenario.py [steps] [repeats] [--fused] [--compare]
"""
from __future__ import annotations

import json
import math
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from arbiter_core import kernels
from arbiter_maze import MazeSim, world_from_dict

PEER = Path(__file__).resolve().parents[1].parent / "shared" / "bench" / "irsim_peer.py"


def peer_world() -> dict:
    cells = [(i, j) for i in range(6) for j in range(6) if (i, j) != (0, 0)]
    boxes = [{"center": [2 + 3.2 * i, 2 + 3.2 * j], "size": [0.8, 0.6],
              "angle": math.degrees((0.3 * k) % 3.14)} for k, (i, j) in enumerate(cells)]
    return {"name": "peer", "start": [3.6, 3.0, 0.0],
            "walls": [[[0, 0], [20, 0], [20, 20], [0, 20], [0, 0]]], "obstacles": boxes}


def run(steps: int = 2000, repeats: int = 5) -> dict:
    world = world_from_dict(peer_world(), source="peer")
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 181)
    rates, collisions = [], 0
    for _ in range(repeats):
        sim = MazeSim(world, robot_radius=0.25, dt=0.1, time_limit=1e9)
        for _ in range(20):
            sim.step(0.3, 0.5)
            sim.range_scan(bearings, 8.0)
        step, scan = sim.step, sim.range_scan
        start = time.perf_counter()
        for _ in range(steps):
            collisions += step(0.3, 0.5)
            scan(bearings, 8.0)
        rates.append(steps / (time.perf_counter() - start))
    x, y, _ = sim.pose
    return {"sim": "arbiter_maze", "steps_per_s": statistics.median(rates), "runs": rates,
            "steps": steps, "repeats": repeats, "collisions": collisions,
            "final_distance_from_circle_centre": math.hypot(x - 3.6, y - 3.6)}


def drive(W, plan, steps, out):
    """``steps`` steps of the scenario's command, each followed by a scan (the fused world's
    functions, bound when compiled); the number of refused steps."""
    refused = 0
    for _ in range(steps):
        refused += world_step(W, 0.3, 0.5)  # noqa: F821 - bound by kernels.compiled
        world_scan(W, plan, 0.0, 0.0, 8.0, out)  # noqa: F821
    return refused


def run_fused(steps: int = 2000, repeats: int = 5) -> dict:
    world = world_from_dict(peer_world(), source="peer")
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 181)
    rates, collisions, out = [], 0, np.empty(181)
    for _ in range(repeats):
        sim = MazeSim(world, robot_radius=0.25, dt=0.1, time_limit=1e9)
        part = sim.fused_world()
        plan = part.offers["scan_plan"](bearings)
        loop = kernels.compiled(drive, part.functions)
        loop(part.state, plan, 20, out)
        start = time.perf_counter()
        collisions += loop(part.state, plan, steps, out)
        rates.append(steps / (time.perf_counter() - start))
        part.finish()
    x, y, _ = sim.pose
    return {"sim": "arbiter_maze (fused)", "steps_per_s": statistics.median(rates), "runs": rates,
            "steps": steps, "repeats": repeats, "collisions": collisions,
            "final_distance_from_circle_centre": math.hypot(x - 3.6, y - 3.6)}


def main(argv: list[str]) -> None:
    compare, fused = "--compare" in argv, "--fused" in argv
    args = [a for a in argv if a not in ("--compare", "--fused")]
    steps = int(args[0]) if args else 2000
    repeats = int(args[1]) if len(args) > 1 else 5
    out = (run_fused if fused else run)(steps, repeats)
    if compare:
        if not PEER.is_file():
            raise SystemExit(f"peer benchmark not found at {PEER}")
        done = subprocess.run([sys.executable, str(PEER), str(steps), str(repeats)],
                              capture_output=True, text=True)
        if done.returncode:
            raise SystemExit(f"the peer benchmark failed (is ir-sim installed?):\n{done.stderr[-2000:]}")
        peer = json.loads(done.stdout.strip().splitlines()[-1])
        out["peer"] = peer
        out["ratio"] = out["steps_per_s"] / peer["steps_per_s"]
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1:])
