"""Closed-loop speed: a whole episode (sense, detect, arbitrate, act, physics, score).

The idiotypic arbiter drives the ``pioneer3dx`` robot through maze world M1 from
paratopes D1 and D2 (the paper's M1 protocol), once per seed and paratope; each
episode's realtime factor is its simulated time over its wall time, and the figure
quoted is the median over all those episodes. (Both paratopes, because a robot that
is stuck costs less per simulated second than one that explores: D1 alone flatters.) The
requirement is at least 1000 (a 300 s episode in 0.3 s of wall time or less) on one
core. Traces and observer hooks are off (``record_trace=False, notify=False``), as
in a batch experiment; one warm-up episode runs first and is not counted.

Prints one JSON object; ``--check`` exits 1 when the median is below ``--min``::

    python benchmarks/closed_loop.py [--world M1] [--seeds 7] [--arbiter idiotypic]
                                     [--paratope D1,D2] [--time-limit 300] [--check] [--min 1000]
                                     [--profile 25]
"""
from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import platform
import pstats
import statistics
import sys
import time

import numpy as np

import arbiter_core as ac
from arbiter_core.episode import run_episode
from arbiter_core.experiments import load_builtin_paratope


def one(world: str, arbiter: str, paratope: np.ndarray, seed: int, time_limit: float | None,
        label: str = "") -> dict:
    start = time.perf_counter()
    res = run_episode(world, arbiter, paratope, seed, robot="pioneer3dx", time_limit=time_limit,
                      record_trace=False, notify=False)
    wall = time.perf_counter() - start
    return {"paratope": label, "seed": seed, "T": res.T, "completed": res.completed, "stalls": res.stalls,
            "iterations": res.iterations, "collisions": res.collisions, "doors": res.doors_crossed,
            "mu_rate": round(res.mu_rate, 4), "wall_s": round(wall, 5),
            "realtime_factor": round(res.T / wall, 1) if wall > 0 else None,
            "us_per_iteration": round(1e6 * wall / max(1, res.iterations), 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default="M1")
    ap.add_argument("--arbiter", default="idiotypic")
    ap.add_argument("--paratope", default="D1,D2", help="comma-separated: D1, D2, D3")
    ap.add_argument("--seeds", type=int, default=7, help="seeds 0..SEEDS-1")
    ap.add_argument("--time-limit", type=float, default=None, help="episode time limit (s); default the world's")
    ap.add_argument("--check", action="store_true", help="exit 1 if the median is below --min")
    ap.add_argument("--min", type=float, default=1000.0)
    ap.add_argument("--profile", type=int, default=0, metavar="N",
                    help="also profile one episode (seed 0) and print the top N functions to stderr")
    args = ap.parse_args(argv)

    names = [n.strip() for n in args.paratope.split(",") if n.strip()]
    mats = {n: load_builtin_paratope(n) for n in names}
    P = mats[names[0]]
    ac.get_registry()
    one(args.world, args.arbiter, P, 10_000, args.time_limit)      # warm-up, not counted
    runs = [one(args.world, args.arbiter, mats[n], s, args.time_limit, n) for n in names for s in range(args.seeds)]
    rtf = statistics.median(r["realtime_factor"] for r in runs)
    out = {
        "benchmark": "closed_loop", "world": args.world, "arbiter": args.arbiter, "robot": "pioneer3dx",
        "paratopes": names, "seeds": args.seeds,
        "realtime_factor": rtf,
        "median_us_per_iteration": statistics.median(r["us_per_iteration"] for r in runs),
        "median_T": statistics.median(r["T"] for r in runs),
        "median_T_completed": (statistics.median(r["T"] for r in runs if r["completed"])
                               if any(r["completed"] for r in runs) else None),
        "median_stalls": statistics.median(r["stalls"] for r in runs),
        "completed": sum(r["completed"] for r in runs), "episodes": len(runs),
        "python": platform.python_version(), "numpy": np.__version__, "machine": platform.machine(),
        "cpu_count": os.cpu_count(), "runs": runs,
    }
    print(json.dumps(out))
    if args.profile:
        prof = cProfile.Profile()
        prof.enable()
        one(args.world, args.arbiter, P, 0, args.time_limit)
        prof.disable()
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(args.profile)
        print(buf.getvalue(), file=sys.stderr)
    if args.check and rtf < args.min:
        print(f"closed_loop: realtime factor {rtf:g} is below {args.min:g}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
