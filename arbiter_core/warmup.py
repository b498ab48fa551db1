"""The background warm-up (``python -m arbiter_core.warmup``): the fused episode loops
compiled into numba's cache once, while the processes that found it cold run the numpy oracles.

Started by :func:`arbiter_core.firstrun.start`. For every registered robot with a fused part
it finds the first registered world whose simulator offers one, and runs a short episode of
each registered arbiter that offers one there (parameters left at their defaults), on the
fused path; then it writes the marker that sends the other processes to the fused path
(:mod:`arbiter_core.firstrun`). One process per cache directory does it (the lock). A
combination it did not run (an arbiter that needs parameters, another simulator) compiles
where it is first needed, as without the warm-up.
"""
from __future__ import annotations

import contextlib
import os
import sys
import traceback

import numpy as np

from . import firstrun, fused, kernels
from .episode import Episode
from .errors import ArbiterError
from .registry import get_registry

#: Simulated seconds of each warm-up episode: a few iterations are enough to compile its loop.
SECONDS = 2.0


def warm() -> list[tuple[str, str, str]]:
    """Run a short fused episode of every robot, world and arbiter as above; what it ran."""
    reg = get_registry()
    ran: list[tuple[str, str, str]] = []
    with kernels.running("numba"):
        for robot in reg.names("robot"):
            spec = reg.get("robot", robot)
            world = next((w for w in reg.names("world") if _fused_world(w, robot)), None) if spec.fused else None
            for arbiter in reg.names("arbiter") if world else ():
                if _episode(world, arbiter, robot):
                    ran.append((world, arbiter, robot))
    return ran


def _fused_world(world: str, robot: str) -> bool:
    """Whether ``world`` opens for ``robot`` in a simulator that offers a fused part."""
    with contextlib.suppress(ArbiterError, TypeError, ValueError):
        offer = getattr(Episode(world, None, None, 0, robot=robot, time_limit=SECONDS, notify=False).sim,
                        "fused_world", None)
        return callable(offer) and offer() is not None
    return False


def _episode(world: str, arbiter: str, robot: str) -> bool:
    """Run ``arbiter`` (default parameters) driving ``robot`` in ``world`` if that takes the
    fused path; whether it did."""
    with contextlib.suppress(ArbiterError, TypeError, ValueError):
        probe = Episode(world, None, None, 0, robot=robot, time_limit=SECONDS, notify=False)
        shape = (len(probe.antibodies), len(probe.detector.antigens))
        paratope = np.random.default_rng(0).uniform(0.0, 1.0, shape)
        ep = Episode(world, arbiter, paratope, 0, robot=robot, time_limit=SECONDS, notify=False)
        if fused.parts(ep) is not None:
            ep.run()
            return True
    return False


def main() -> int:
    """Warm the cache unless another process does it or has done it; 0 either way."""
    cache = kernels.cache_dir()
    with firstrun.holding(cache) as held:
        if not held or firstrun.state_marked(cache):
            return 0
        try:
            warm()
        except Exception:            # recorded for the processes that wait on it, which then compile themselves
            firstrun.finish(cache, traceback.format_exc())
            return 1
        firstrun.finish(cache)
    return 0


if __name__ == "__main__":
    os.nice(10)                      # behind the workers that run on the oracles meanwhile
    sys.exit(main())
