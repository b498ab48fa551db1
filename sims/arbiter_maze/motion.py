"""The maze's physics step as kernels (:mod:`arbiter_core.kernels`): the disc against the walls'
collision grid and the closed doors, and one step of the unicycle with the door rule. Scalar
code, so its own oracle (CPython runs the source, numba compiles it)."""
from __future__ import annotations

import math

import numpy as np

from arbiter_core.doors import update_doors
from arbiter_core.geometry import dist_point_segment, wrap
from arbiter_core.kernels import kernel


@kernel
def overlaps(x, y, r, grid, starts, entries, closed_lines):
    """Whether the disc of radius ``r`` at (x, y) comes closer than r to a wall (the packed
    :class:`~arbiter_maze.geometry.SegmentGrid`: ``grid`` = (1 / cell, first i, first j,
    cells along i, cells along j), cell c's entries (x1, y1, ex, ey, 1 / |e|^2) at
    ``entries[starts[c]:starts[c + 1]]``) or to a closed door (``closed_lines``, k x 2 x 2)."""
    inv, i0, j0, ni, nj = grid
    i = math.floor(x * inv) - i0
    j = math.floor(y * inv) - j0
    if 0 <= i < ni and 0 <= j < nj:
        c = int(i * nj + j)
        r2 = r * r
        for q in range(starts[c], starts[c + 1]):
            x1, y1, ex, ey, il2 = entries[q, 0], entries[q, 1], entries[q, 2], entries[q, 3], entries[q, 4]
            dx, dy = x - x1, y - y1
            t = (dx * ex + dy * ey) * il2
            if t < 0.0:
                t = 0.0
            elif t > 1.0:
                t = 1.0
            qx, qy = dx - t * ex, dy - t * ey
            if qx * qx + qy * qy < r2:
                return True
    for s in range(closed_lines.shape[0]):
        if dist_point_segment(x, y, closed_lines[s, 0, 0], closed_lines[s, 0, 1],
                              closed_lines[s, 1, 0], closed_lines[s, 1, 1]) < r:
            return True
    return False


@kernel
def advance(x, y, th, v, omega, dt, r, grid, starts, entries, closed_lines, doors, closed, transit, closing):
    """One step of ``dt`` of a unicycle commanded (v, omega) from (x, y, th): the exact arc in
    sub-steps no longer than ``r``, each tested by :func:`overlaps` (a contact refuses the
    whole move), then the door rule (:func:`arbiter_core.doors.update_doors` on ``doors``,
    ``closed``, ``transit``, ``closing``). Returns (collided, x, y, theta, distance, number
    of doors closed)."""
    dist = abs(v) * dt
    parts = 1 if dist <= r else int(math.ceil(dist / r))
    path = np.empty((parts + 1, 2))
    path[0, 0], path[0, 1] = x, y
    for k in range(1, parts + 1):
        h = dt * k / parts
        dth = omega * h
        if abs(dth) < 1e-9:
            mid = th + 0.5 * dth
            nx, ny = x + v * h * math.cos(mid), y + v * h * math.sin(mid)
        else:
            rad = v / omega
            nx = x + rad * (math.sin(th + dth) - math.sin(th))
            ny = y - rad * (math.cos(th + dth) - math.cos(th))
        if dist > 0.0 and overlaps(nx, ny, r, grid, starts, entries, closed_lines):
            return True, x, y, th, 0.0, 0
        path[k, 0], path[k, 1] = nx, ny
    count = 0
    if dist > 0.0 and doors.shape[0]:
        count = update_doors(path, parts + 1, doors, closed, transit, r, closing)
    return False, path[parts, 0], path[parts, 1], wrap(th + omega * dt), dist, count
