"""Range-scan speed: one 181-beam, 180 degree, 8 m laser scan in a world.

Draws ``poses`` free robot poses at random (seeded) in each world and times ``number``
scans at each pose ``repeat`` times with ``timeit``. A pose's time is the best of its
repeats (timeit's convention: the others measure interference from other processes);
``scan_median_us`` is the median of those over the poses (the requirement: at most 40
microseconds in M1), ``all_samples_median_us`` the median of every repeat, interference
included. Two seconds of untimed scans come first (``--warmup``). ``kernel_median_us`` is
the scan alone, called ``number`` times in a compiled loop through the simulator's fused
part (what a fused episode pays: no Python between scans). Also times one physics step.

Prints one JSON object::

    python benchmarks/scan_bench.py [--worlds M1 M2] [--poses 40] [--number 200] [--repeat 5] [--warmup 2]
"""
from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import time
import timeit

import numpy as np

import arbiter_core as ac
from arbiter_core import kernels


def scan_many(W, plan, number, out):
    """``number`` scans from the robot's pose (the fused world's, bound when compiled)."""
    for _ in range(number):
        world_scan(W, plan, 0.0, 0.0, 8.0, out)  # noqa: F821 - bound by kernels.compiled


def kernel_us(sim, bearings: np.ndarray, number: int, repeat: int) -> float | None:
    """The best per-scan time of ``number`` scans in one compiled loop; None without numba."""
    if not kernels.numba_present():
        return None
    part = sim.fused_world()
    plan, out = part.offers["scan_plan"](bearings), np.empty(len(bearings))
    loop = kernels.compiled(scan_many, part.functions)
    loop(part.state, plan, 1, out)
    return min(timeit.repeat(lambda: loop(part.state, plan, number, out), number=1, repeat=repeat)) / number * 1e6


def bench(world: str, poses: int, number: int, repeat: int, warmup: float = 2.0, seed: int = 0) -> dict:
    sim = ac.get_registry().open_world(world, time_limit=1e9)
    w = sim.world
    rng = np.random.default_rng(seed)
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 181)
    x0, y0, x1, y1 = w.bounds
    deadline = time.perf_counter() + warmup                 # let the CPU settle first
    while time.perf_counter() < deadline:
        sim.range_scan(bearings, 8.0)
    best, samples, kernel = [], [], []
    while len(best) < poses:
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if w.blocked_by(x, y, sim.robot_radius) is not None:
            continue
        sim.set_pose(x, y, rng.uniform(-math.pi, math.pi))
        times = [t / number * 1e6 for t in
                 timeit.repeat(lambda: sim.range_scan(bearings, 8.0), number=number, repeat=repeat)]
        best.append(min(times))
        samples += times
        kernel.append(kernel_us(sim, bearings, number, repeat))
    sim.reset()
    step = [t / 1000 * 1e6 for t in timeit.repeat(lambda: sim.step(0.3, 0.2), number=1000, repeat=repeat)]
    return {"world": world, "edges": len(sim._caster), "poses": poses,
            "scan_median_us": statistics.median(best), "scan_p90_us": float(np.percentile(best, 90)),
            "scan_min_us": min(best), "all_samples_median_us": statistics.median(samples),
            "kernel_median_us": statistics.median(kernel) if None not in kernel else None,
            "step_us": min(step)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--worlds", nargs="+", default=["M1", "M2"])
    p.add_argument("--poses", type=int, default=40)
    p.add_argument("--number", type=int, default=200)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--warmup", type=float, default=2.0, help="seconds of untimed scans first")
    a = p.parse_args()
    out = {"python": platform.python_version(), "numpy": np.__version__,
           "results": [bench(w, a.poses, a.number, a.repeat, a.warmup) for w in a.worlds]}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
