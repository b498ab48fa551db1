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


#: Dekker's splitting constant, 2**27 + 1: splits a double into two halves whose products are exact.
SPLIT = 134217729.0


@jitable
def _square(a):
    """a * a as an unevaluated sum hi + lo, exactly (Dekker's product)."""
    hi = a * a
    c = SPLIT * a
    ah = c - (c - a)
    al = a - ah
    return hi, ((ah * ah - hi) + 2.0 * ah * al) + al * al


@jitable
def hypot(x, y):
    """``math.hypot(x, y)`` to the bit, as CPython computes it, wherever the result is a normal
    number: sqrt(x^2 + y^2) correctly rounded. The squares and their sum are kept exactly as pairs of doubles, the square root
    of the sum is taken once and corrected by one Newton step on the exact residual. (numba's
    ``math.hypot`` is the C library's, which is not correctly rounded everywhere.)"""
    a, b = abs(x), abs(y)
    if a < b:
        a, b = b, a
    if a == math.inf or b == math.inf:
        return math.inf
    if a != a or b != b:
        return math.nan
    if b == 0.0:
        return a
    m, e = math.frexp(a)
    scale = 1.0
    if e > 500 or e < -500:                      # keep the squares finite and normal
        scale = math.ldexp(1.0, e - 1)
        a, b = a / scale, b / scale
    p1, e1 = _square(a)
    p2, e2 = _square(b)
    s = p1 + p2
    t = s - p1
    lo = ((p1 - (s - t)) + (p2 - t)) + e1 + e2
    h = math.sqrt(s + lo)
    hh, he = _square(h)
    r = ((s - hh) + lo) - he
    return (h + r / (2.0 * h)) * scale
