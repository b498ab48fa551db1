"""Range-scan speed: one 181-beam, 180 degree, 8 m laser scan in a world.

Draws ``poses`` free robot poses at random (seeded) in each world and times ``number``
scans at each pose ``repeat`` times with ``timeit``. A pose's time is the best of its
repeats (timeit's convention: the others measure interference from other processes);
``scan_median_us`` is the median of those over the poses (the requirement: at most 40
microseconds in M1), ``all_samples_median_us`` the median of every repeat, interference
included. Two seconds of untimed scans come first (``--warmup``). ``kernel_median_us`` is
the scan alone, called ``number`` times in a compiled loop through the simulator's fused
part (what a fused episode pays: no Python between scans). Also times one physics step.

``--peer DIR`` compares the scan kernel with another checkout's (``DIR/sims/arbiter_maze/kernels.py``,
taking the same edge sets and index, e.g. main before a change) in the same process: at each
pose both run ``number`` scans in a compiled loop, alternately, ``repeat`` times, after checking
that they give the same bits; ``uniform_us`` and ``peer_uniform_us`` are the medians over poses
of each one's best, ``peer_ratio`` the median over poses of peer / this.

Prints one JSON object::

    python benchmarks/scan_bench.py [--worlds M1 M2] [--poses 40] [--number 200] [--repeat 5] [--warmup 2] [--peer DIR]
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import math
import platform
import statistics
import sys
import time
import timeit
from pathlib import Path

import numpy as np

import arbiter_core as ac
from arbiter_core import kernels
from arbiter_maze import kernels as maze_kernels
from arbiter_maze.raycast import CULL_ABOVE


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


def uniform_many(walls, index, doors, closed, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot, m_x, m_y, R, cull,
                 res, number):
    """``number`` calls of a scan kernel (``scan``, bound by kernels.compiled) on the same arguments."""
    for _ in range(number):
        scan(walls, index, doors, closed, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot,  # noqa: F821
             m_x, m_y, R, cull, res)


def peer_loop(peer: str):
    """The compiled loop over another checkout's scan kernel (its module loaded under its own name)."""
    path = Path(peer) / "sims" / "arbiter_maze" / "kernels.py"
    spec = importlib.util.spec_from_file_location("peer_maze_kernels", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return kernels.compiled(uniform_many, {"scan": module.scan_uniform})


def peer_times(sim, bearings: np.ndarray, loops: tuple, number: int, repeat: int) -> tuple[float, float]:
    """The best per-scan time of this tree's and the peer's kernel at the simulator's pose, alternated."""
    rc, (x, y, th) = sim._caster, sim.pose
    plan = rc._plan_of(bearings)
    a = th + plan.centre
    args = (rc.walls.arrays, rc.index, rc.doors.arrays, sim.doors.closed, x, y, math.cos(a), math.sin(a),
            math.cos(th), math.sin(th), plan.inv_step, plan.off_top, plan.off_bot, plan.m_x, plan.m_y, 8.0,
            len(rc) > CULL_ABOVE)
    outs = [np.empty(plan.n), np.empty(plan.n)]
    for loop, out in zip(loops, outs):
        loop(*args, out, 1)
    if not np.array_equal(*outs):
        raise SystemExit(f"the peer's scan differs from this tree's at {sim.pose}")
    best = [math.inf, math.inf]
    for _ in range(repeat):
        for k, (loop, out) in enumerate(zip(loops, outs)):
            t = timeit.timeit(lambda: loop(*args, out, number), number=1) / number * 1e6
            best[k] = min(best[k], t)
    return best[0], best[1]


def bench(world: str, poses: int, number: int, repeat: int, warmup: float = 2.0, seed: int = 0,
          peer: str | None = None) -> dict:
    sim = ac.get_registry().open_world(world, time_limit=1e9)
    w = sim.world
    rng = np.random.default_rng(seed)
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 181)
    x0, y0, x1, y1 = w.bounds
    deadline = time.perf_counter() + warmup                 # let the CPU settle first
    while time.perf_counter() < deadline:
        sim.range_scan(bearings, 8.0)
    best, samples, kernel, pair = [], [], [], []
    loops = (kernels.compiled(uniform_many, {"scan": maze_kernels.scan_uniform}), peer_loop(peer)) if peer else ()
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
        if loops:
            pair.append(peer_times(sim, bearings, loops, number, repeat))
    sim.reset()
    step = [t / 1000 * 1e6 for t in timeit.repeat(lambda: sim.step(0.3, 0.2), number=1000, repeat=repeat)]
    versus = {"uniform_us": statistics.median(p[0] for p in pair),
              "peer_uniform_us": statistics.median(p[1] for p in pair),
              "peer_ratio": statistics.median(p[1] / p[0] for p in pair)} if pair else {}
    return {"world": world, "edges": len(sim._caster), "poses": poses,
            "scan_median_us": statistics.median(best), "scan_p90_us": float(np.percentile(best, 90)),
            "scan_min_us": min(best), "all_samples_median_us": statistics.median(samples),
            "kernel_median_us": statistics.median(kernel) if None not in kernel else None,
            "step_us": min(step), **versus}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--worlds", nargs="+", default=["M1", "M2"])
    p.add_argument("--poses", type=int, default=40)
    p.add_argument("--number", type=int, default=200)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--warmup", type=float, default=2.0, help="seconds of untimed scans first")
    p.add_argument("--peer", help="another checkout whose scan kernel to time beside this one (same poses)")
    a = p.parse_args()
    out = {"python": platform.python_version(), "numpy": np.__version__,
           "results": [bench(w, a.poses, a.number, a.repeat, a.warmup, peer=a.peer) for w in a.worlds]}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
