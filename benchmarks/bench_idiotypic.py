"""Median time of one idiotypic select plus reinforce (Eqs. 6-14), N = 16, L = 8.

The network is the paper's: P drawn in [0.50, 0.75] as the initial paratopes D1-D3,
Table 3's idiotope, b = 80, k1 = 0.65, k2 = 0.05. One call is
``arbiter.select(net, presentation, rng)`` followed by
``arbiter_core.reinforce(net, selection, dominant, tau)``, over a cycle of 8
presentations built beforehand (dominant antigen by Table 1's priorities, free and
stalled ones) with tau alternating +-0.1. A batch of ``--number`` cycles timed by
timeit, divided by its number of calls, is one sample; the figure is the median over
``--repeat`` samples. Loop overhead is included, so it is an upper bound.

Prints one JSON object. The target is 25 microseconds; ``--check`` exits 1
when the median is above ``--limit``::

    python benchmarks/bench_idiotypic.py [--repeat 51] [--number 200] [--limit 25] [--check]
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import timeit

import numpy as np

import arbiter_core as ac

#: Table 1 priorities of antigens 0..7.
PRIORITIES = (2, 2, 2, 0, 3, 4, 5, 1)
PRESENTING = [{3}, {3, 7}, {0, 3}, {1, 4}, {1, 4, 5}, {3}, {4, 5, 6}, {2, 3, 7}]


def bench(repeat: int, number: int, *, arbiter: str = "idiotypic", seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    net = ac.ImmuneNetwork(rng.uniform(0.50, 0.75, (16, 8)), ac.TABLE3_IDIOTOPE)
    arb = ac.create_arbiter(arbiter)
    arb.reset(net, rng)
    select, reinforce = arb.select, ac.reinforce
    steps = [(p, p.dominant, 0.1 if k % 2 else -0.1)
             for k, p in enumerate(ac.Presentation.by_priority(s, PRIORITIES) for s in PRESENTING)]

    def batch() -> None:
        for pres, dominant, tau in steps:
            reinforce(net, select(net, pres, rng), dominant, tau)

    for _ in range(20):  # warm up
        batch()
    calls = number * len(steps)
    samples = [t / calls * 1e6 for t in timeit.repeat(batch, number=number, repeat=repeat)]
    return {"median_us": round(statistics.median(samples), 3), "min_us": round(min(samples), 3),
            "max_us": round(max(samples), 3), "calls_per_sample": calls}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=51, help="samples (default 51)")
    ap.add_argument("--number", type=int, default=200, help="cycles of 8 calls per sample (default 200)")
    ap.add_argument("--limit", type=float, default=25.0, help="target for the median, microseconds (default 25)")
    ap.add_argument("--check", action="store_true", help="exit 1 if the median is above --limit")
    ap.add_argument("--arbiter", default="idiotypic", help="registered arbiter to time (default idiotypic)")
    args = ap.parse_args(argv)
    if args.repeat < 1 or args.number < 1:
        ap.error("--repeat and --number must be at least 1")
    result = bench(args.repeat, args.number, arbiter=args.arbiter)
    out = {
        "benchmark": f"{args.arbiter} select + reinforce",
        "N": 16, "L": 8, "params": {"b": 80.0, "k1": 0.65, "k2": 0.05} if args.arbiter == "idiotypic" else {},
        **result,
        "repeat": args.repeat, "number": args.number,
        "target_us": args.limit, "meets_target": result["median_us"] <= args.limit,
        "python": platform.python_version(), "numpy": np.__version__, "machine": platform.machine(),
    }
    print(json.dumps(out))
    return 1 if args.check and not out["meets_target"] else 0


if __name__ == "__main__":
    sys.exit(main())
