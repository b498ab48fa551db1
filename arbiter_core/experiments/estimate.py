"""What a plan will cost, said before it runs: its runs, their iterations at most, the time.

A run ends when its robot has crossed every door or at its stage's time limit, so it
takes at most ``time limit / delta`` iterations (+1). The time is read off the
closed-loop benchmark's own figure: :data:`SECONDS_PER_ITERATION`, the median wall time
of one closed-loop iteration on one core (``python benchmarks/closed_loop.py``, its
``median_us_per_iteration``: the idiotypic arbiter driving the Pioneer through M1 from
D1 and D2). The estimate is an upper bound of the CPU time, shared among the workers;
the start-up (workers, compiling the kernels) comes on top. Other robots, worlds and
arbiters cost more or less per iteration.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

#: Seconds of one closed-loop iteration on one core: ``python benchmarks/closed_loop.py --seeds 5``'s
#: ``median_us_per_iteration``, 378.8 µs on this project's 2-core machine under a load average of
#: 3.4 (realtime factor 1321), rounded.
SECONDS_PER_ITERATION = 380e-6


@dataclass(frozen=True)
class Estimate:
    """A plan's size and its time at most: ``runs``, ``iterations`` (None when the stages'
    limits are not known), ``cpu_seconds`` on one core and ``seconds`` on ``workers``."""

    runs: int
    iterations: int | None
    workers: int
    cpu_seconds: float | None
    seconds: float | None

    def line(self) -> str:
        """``plans 168 runs, at most 504,168 iterations: at most about 23 s on 2 workers (...)``."""
        head = f"plans {self.runs:,} run{'' if self.runs == 1 else 's'}"
        if self.iterations is None or self.seconds is None:
            return head
        return (f"{head}, at most {self.iterations:,} iterations: at most about {duration(self.seconds)} on "
                f"{self.workers} worker{'' if self.workers == 1 else 's'} ({1e6 * SECONDS_PER_ITERATION:g} µs per "
                f"iteration, benchmarks/closed_loop.py)")


def estimate(exp: object, workers: int | None = None) -> Estimate:
    """The :class:`Estimate` of an experiment or a sweep (anything with ``total_runs`` and
    ``max_iterations``) on ``workers`` (default: this machine's cores)."""
    workers = max(1, workers or os.cpu_count() or 1)
    iterations = getattr(exp, "max_iterations", None)
    cpu = None if iterations is None else iterations * SECONDS_PER_ITERATION
    return Estimate(int(getattr(exp, "total_runs")), iterations, workers, cpu,
                    None if cpu is None else cpu / workers)


def duration(seconds: float) -> str:
    """``42 s``, ``12 min``, ``3.5 h``, ``12 days``, ``3.2 years``: the unit that reads best."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.0f} min"
    if seconds < 48 * 3600:
        return f"{seconds / 3600:.1f} h"
    if seconds < 730 * 86400:
        return f"{seconds / 86400:.0f} days"
    return f"{seconds / (365.25 * 86400):.3g} years"
