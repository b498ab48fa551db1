"""Plane geometry that simulators and sensor models share: angle wrapping, point to segment.

Both are scalar code marked :func:`~arbiter_core.kernels.jitable`: plain Python where Python
calls them, compiled inside the compiled kernels that call them, the same bits either way.
"""
from __future__ import annotations

import math

from .kernels import jitable

TWO_PI = 2.0 * math.pi


@jitable
def wrap(a):
    """The angle ``a`` (rad) in [-pi, pi) (Python's float modulo)."""
    return (a + math.pi) % TWO_PI - math.pi


@jitable
def dist_point_segment(px, py, ax, ay, bx, by):
    """Distance from the point (px, py) to the segment (ax, ay)-(bx, by): a square root,
    correctly rounded everywhere, rather than ``math.hypot``, whose algorithm differs
    between CPython and numba."""
    ex, ey = bx - ax, by - ay
    dx, dy = px - ax, py - ay
    l2 = ex * ex + ey * ey
    t = 0.0 if l2 == 0.0 else min(1.0, max(0.0, (dx * ex + dy * ey) / l2))
    qx, qy = dx - t * ex, dy - t * ey
    return math.sqrt(qx * qx + qy * qy)
