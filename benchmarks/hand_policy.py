"""A fixed hand-written policy through the Pioneer's own antigens and antibodies.

A sanity check of the closed loop, not an arbiter under comparison: each iteration runs
the antibody this table names for the dominant antigen (alternating reverse 1 and 2 when
stalled), with no learning. If it finishes the mazes, the simulator, sensors, antigens and
antibodies are fit for the task, and what the learning arbiters do is down to arbitration
and reinforcement. Prints one JSON line per world.

Usage: python benchmarks/hand_policy.py [seeds]
"""
import json
import sys

import numpy as np

from arbiter_core.episode import Episode

#: dominant antigen -> antibody: object left -> slow right 35, centre -> reverse spin 1,
#: right -> slow left 35, open -> wander max, close -> wander min, stalled -> reverse 1/2,
#: blocked behind -> fast centre, marker -> track blobs.
POLICY = {0: 6, 1: 0, 2: 7, 3: 11, 4: 12, 5: 14, 6: 3, 7: 13}


def tour(world: str, seed: int) -> dict:
    episode = Episode(world, None, None, seed, time_limit=1500, record_trace=False, robot="pioneer3dx")
    while not episode.done:
        d = episode.presentation.dominant
        episode.step(15 if d == 5 and episode.iterations % 2 else POLICY[d])
    r = episode.result()
    return {"seed": seed, "T": round(r.T, 1), "completed": r.completed, "stalls": r.stalls,
            "collisions": r.collisions}


def main() -> None:
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    for world in ("M1", "M2"):
        runs = [tour(world, s) for s in range(seeds)]
        print(json.dumps({"benchmark": "hand_policy", "world": world,
                          "completed": sum(r["completed"] for r in runs), "runs_total": len(runs),
                          "median_T": float(np.median([r["T"] for r in runs])), "runs": runs}))


if __name__ == "__main__":
    main()
