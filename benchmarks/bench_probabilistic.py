"""Median select time of every probabilistic arbiter (R1-R9, rl-only, probabilistic).

N = 16 antibodies, L = 8 antigens (the paper's sizes), P drawn in [0.50, 0.75] as
the paper's initial paratopes, Table 3 idiotope. Each batch calls ``select`` over a
cycle of 8 presentations (dominant antigen by Table 1's priorities; stalled and
free ones, so R7-R9 see both cases) with ``network.last_tau`` alternating in sign
(so R6 sees both cases); a batch's time over its number of calls is one sample,
and the figure quoted is the median over ``--repeat`` samples (timeit). Loop
overhead is included, so the figures are an upper bound.

Prints JSON; exits 1 if a median exceeds ``--limit`` microseconds (default 25)::

    python benchmarks/bench_probabilistic.py [--repeat 51] [--number 250] [--limit 25]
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
from arbiter_core import ImmuneNetwork, Presentation

ARBITERS = ["rl-only", "R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9", "probabilistic"]
#: Table 1 priorities of antigens 0..7.
PRIORITIES = (2, 2, 2, 0, 3, 4, 5, 1)
PRESENTING = [{3}, {3, 7}, {0, 3}, {1, 4}, {4, 5}, {3}, {4, 5, 6}, {2, 3, 7}]


def bench(name: str, repeat: int, number: int, seed: int = 0) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    net = ImmuneNetwork(rng.uniform(0.5, 0.75, (16, 8)), ac.TABLE3_IDIOTOPE)
    seq = [Presentation.by_priority(p, PRIORITIES) for p in PRESENTING]
    taus = [0.1 if k % 2 else -0.1 for k in range(len(seq))]
    arb = ac.create_arbiter(name)
    arb.reset(net, rng)
    select = arb.select
    pairs = list(zip(seq, taus))

    def batch() -> None:
        for pres, tau in pairs:
            net.last_tau = tau
            select(net, pres, rng)

    batch()  # warm up (and fill per-presentation caches)
    calls = number * len(pairs)
    samples = [t / calls * 1e6 for t in timeit.repeat(batch, number=number, repeat=repeat)]
    return {"median_us": round(statistics.median(samples), 3), "min_us": round(min(samples), 3)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=51, help="samples per arbiter (default 51)")
    ap.add_argument("--number", type=int, default=250, help="batches of 8 selects per sample (default 250)")
    ap.add_argument("--limit", type=float, default=25.0, help="limit on the median, microseconds (default 25)")
    args = ap.parse_args(argv)
    results = {name: bench(name, args.repeat, args.number) for name in ARBITERS}
    worst = max(r["median_us"] for r in results.values())
    out = {
        "benchmark": "probabilistic select", "N": 16, "L": 8, "unit": "microseconds per select",
        "repeat": args.repeat, "calls_per_sample": args.number * len(PRESENTING),
        "limit_us": args.limit, "ok": worst <= args.limit, "worst_median_us": worst,
        "python": platform.python_version(), "numpy": np.__version__,
        "arbiters": results,
    }
    print(json.dumps(out))
    return 0 if out["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
