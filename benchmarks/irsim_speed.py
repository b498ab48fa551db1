"""Speed of the IR-SIM backend (sims/arbiter_irsim; needs ``pip install -e '.[irsim]'``).

Three figures, medians of ``repeats``:

* ``irsim_raw_steps_per_s``: IR-SIM 2.12 alone on the scene our adapter builds for M1:
  ``env.step`` with its lidar2d (181 beams, 8 m) updated every step, constant command
  v = 0.3 m/s, w = 0.5 rad/s, as in the peer scenario;
* ``adapter_steps_per_s``: the same steps through :class:`~arbiter_irsim.sim.IRSimWorld`
  (stall handling, doors), the lidar read every 5th step as the episode loop does (every
  0.5 s); ``adapter_scan_every_step_steps_per_s``: read after every step, like the raw figure;
* ``closed_loop_sim_s_per_wall_s``: a whole closed loop (idiotypic, D1, 300 s) on irsim:M1,
  and the same on the maze simulator's M1 for reference.

Prints one JSON line. Usage: python benchmarks/irsim_speed.py [steps] [repeats]
"""
from __future__ import annotations

import json
import math
import statistics
import sys
import time

import numpy as np


def raw_rate(steps: int) -> float:
    from arbiter_core import get_registry
    from arbiter_irsim.sim import IRSimWorld

    world = get_registry().open_world("irsim:M1")
    assert isinstance(world, IRSimWorld)
    world.robot.sensors = [world.lidar]          # IR-SIM's own per-step lidar update, as shipped
    env, action = world.env, np.array([[0.3], [0.5]])
    for _ in range(20):
        env.step(action=action)
    start = time.perf_counter()
    for _ in range(steps):
        env.step(action=action)
        env.get_lidar_scan()
    return steps / (time.perf_counter() - start)


def adapter_rate(steps: int, scan_every: int) -> float:
    from arbiter_core import get_registry

    world = get_registry().open_world("irsim:M1", time_limit=1e6)
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 181)
    for _ in range(20):
        world.step(0.3, 0.5)
    start = time.perf_counter()
    for k in range(steps):
        world.step(0.3, 0.5)
        if k % scan_every == 0:
            world.range_scan(bearings, 8.0, offset=(0.15, 0.0))
    return steps / (time.perf_counter() - start)


def closed_loop_rate(world: str, limit: float = 300.0) -> float:
    from arbiter_core.experiments import load_builtin_paratope
    from arbiter_core.episode import run_episode

    start = time.perf_counter()
    res = run_episode(world, "idiotypic", load_builtin_paratope("D1"), 5, time_limit=limit,
                      arbiter_params={"b": 80, "k1": 0.65, "k2": 0.05}, robot="pioneer3dx")
    return res.T / (time.perf_counter() - start)


def main() -> None:
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    from arbiter_core.errors import ArbiterInputError
    from arbiter_irsim.extra import require_irsim

    try:
        irsim = require_irsim()           # quietly: IR-SIM prints the matplotlib backends it tries
    except ArbiterInputError as exc:
        print(json.dumps({"bench": "irsim_speed", "skipped": str(exc)}))
        return

    closed_loop_rate("irsim:M1", 5.0)           # imports and first-use costs
    out = {"bench": "irsim_speed", "irsim": irsim.__version__, "steps": steps, "repeats": repeats,
           "irsim_raw_steps_per_s": statistics.median(raw_rate(steps) for _ in range(repeats)),
           "adapter_steps_per_s": statistics.median(adapter_rate(steps, 5) for _ in range(repeats)),
           "adapter_scan_every_step_steps_per_s": statistics.median(adapter_rate(steps, 1) for _ in range(repeats)),
           "closed_loop_sim_s_per_wall_s": {"irsim:M1": statistics.median(closed_loop_rate("irsim:M1")
                                                                          for _ in range(repeats)),
                                            "M1": statistics.median(closed_loop_rate("M1") for _ in range(repeats))}}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
