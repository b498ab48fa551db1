"""The reference reactive controller (arbiter_maze.reference) through M1 and M2.

A check of the maze designs, not a result of the paper: how long a simple controller that
steers towards visible markers and wanders otherwise takes to cross every door. Prints
one JSON object with the task times per seed and their mean; ``--render DIR`` also draws
the first three tours over each map (DIR/WORLD-tours.png).

    python benchmarks/maze_tour.py [--seeds 10] [--render DIR]
"""
from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import arbiter_core as ac
from arbiter_core.views.plotting import render_world
from arbiter_maze.reference import reference_tour


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--worlds", nargs="+", default=["M1", "M2"])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--render", type=Path, default=None)
    a = p.parse_args()
    out = {}
    for name in a.worlds:
        sim = ac.get_registry().open_world(name)
        runs = [reference_tour(sim, seed) for seed in range(a.seeds)]
        times = [r.time for r in runs]
        out[name] = {"completed": sum(r.completed for r in runs), "runs": len(runs),
                     "mean_T": statistics.mean(times), "median_T": statistics.median(times),
                     "min_T": min(times), "max_T": max(times),
                     "mean_collisions": statistics.mean(r.collisions for r in runs),
                     "mean_path_m": statistics.mean(r.distance for r in runs),
                     "T": [round(t, 1) for t in times]}
        if a.render:
            a.render.mkdir(parents=True, exist_ok=True)
            render_world(sim.world_map(), a.render / f"{name}-tours.png",
                         trajectories=[(f"seed {i}: {r.time:.0f} s", r.path) for i, r in enumerate(runs[:3])],
                         title=f"{name}: reference controller")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
