"""Range-scan speed: one 181-beam, 180 degree, 8 m laser scan in a world.

Draws ``poses`` free robot poses at random (seeded) in each world and times ``number``
scans at each pose ``repeat`` times with ``timeit``. A pose's time is the best of its
repeats (timeit's convention: the others measure interference from other processes);
``scan_median_us`` is the median of those over the poses (the requirement: at most 40
microseconds in M1), ``all_samples_median_us`` the median of every repeat, interference
included. Two seconds of untimed scans come first (``--warmup``). Also times one physics
step.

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


def bench(world: str, poses: int, number: int, repeat: int, warmup: float = 2.0, seed: int = 0) -> dict:
    sim = ac.get_registry().open_world(world, time_limit=1e9)
    w = sim.world
    rng = np.random.default_rng(seed)
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 181)
    x0, y0, x1, y1 = w.bounds
    deadline = time.perf_counter() + warmup                 # let the CPU settle first
    while time.perf_counter() < deadline:
        sim.range_scan(bearings, 8.0)
    best, samples = [], []
    while len(best) < poses:
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if w.blocked_by(x, y, sim.robot_radius) is not None:
            continue
        sim.set_pose(x, y, rng.uniform(-math.pi, math.pi))
        times = [t / number * 1e6 for t in
                 timeit.repeat(lambda: sim.range_scan(bearings, 8.0), number=number, repeat=repeat)]
        best.append(min(times))
        samples += times
    sim.reset()
    step = [t / 1000 * 1e6 for t in timeit.repeat(lambda: sim.step(0.3, 0.2), number=1000, repeat=repeat)]
    return {"world": world, "edges": len(sim._caster), "poses": poses,
            "scan_median_us": statistics.median(best), "scan_p90_us": float(np.percentile(best, 90)),
            "scan_min_us": min(best), "all_samples_median_us": statistics.median(samples),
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
