"""The door rule of the :class:`~arbiter_core.protocols.Simulation` protocol, shared by simulators.

A door counts as crossed when the robot's centre moves from one side of the door's line to
the other through it (and then leaves the line by its radius, which each simulator checks
with its own distance). :func:`crosses_line` is that test; every simulator that implements
the protocol calls it, so the maze simulator and the IR-SIM backend close doors by one rule.
"""
from __future__ import annotations


def side_of(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    """Cross product sign: > 0 when ``p`` is left of the directed line a->b."""
    return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])


def crosses_line(p: tuple[float, float], q: tuple[float, float],
                 a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether moving from ``p`` to ``q`` takes a point from one side of segment a-b to
    the other through the segment. A point on the line counts as being on its right, so
    a move that ends on the line and a move that starts there are one crossing, not two."""
    sp = side_of(p, a, b) > 0.0
    sq = side_of(q, a, b) > 0.0
    if sp == sq:
        return False
    d1x, d1y = q[0] - p[0], q[1] - p[1]
    d2x, d2y = b[0] - a[0], b[1] - a[1]
    den = d1x * d2y - d1y * d2x
    if den == 0.0:
        return False
    u = ((a[0] - p[0]) * d1y - (a[1] - p[1]) * d1x) / den     # position along a-b
    return 0.0 <= u <= 1.0
