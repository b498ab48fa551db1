"""Compiled kernels of the maze's hot path: range scans, line of sight, one physics step.

Each kernel does, one edge or one sub-step at a time, the same arithmetic in the same
order as the numpy/Python code it replaces (:class:`~arbiter_maze.raycast.RayCaster`'s
methods, :meth:`~arbiter_maze.sim.MazeSim.step`), so results are bit-identical; that
code stays the oracle, run with ``ARBITER_KERNELS=numpy`` (see
:mod:`arbiter_core.kernels`). Cosines and sines of given angles are computed by the
caller, so that both paths share them; ``math.atan2`` is libm's, as numpy's arctan2.
"""
from __future__ import annotations

import math

import numpy as np

from arbiter_core.kernels import jit

#: Smallest line distance for which an edge is considered (the origin on an edge's
#: line sees it edge-on: zero width).
S_MIN = 1e-12
TWO_PI = 2.0 * math.pi


@jit
def _beam(B: float, inv_step: float, offset: float, n: int) -> int:
    k = math.floor(B * inv_step + offset)
    if k < -1.0:
        k = -1.0
    if k > n - 1.0:
        k = n - 1.0
    return int(k)


@jit
def _bearing(px, py, vid, angles, ox, oy, c, d, end, e):
    """The bearing (atan2) of edge e's end point from the origin, the scan centre along +x;
    computed once per vertex (``vid``: each end point's vertex) and kept in ``angles``."""
    v = vid[end, e]
    B = angles[v]
    if B != B:
        zx, zy = px[end, e] - ox, py[end, e] - oy
        B = angles[v] = math.atan2(zy * c - zx * d, zx * c + zy * d)
    return B


@jit
def scan_uniform(px, py, nx, ny, vid, n_vertices, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot,
                 m_x, m_y, R, cull, res):
    """RayCaster._scan_uniform for one origin, into ``res`` (n beams): per edge, the beams
    its bearing interval spans (slots k and k + n are beam k), the nearest hit per slot.
    (Arrays are passed in rather than returned: boxing a new array costs more than the
    arithmetic.)"""
    n2 = len(m_x)
    n = n2 // 2
    out = np.full(n2, R)
    angles = np.full(n_vertices, np.nan)
    for e in range(len(nx)):
        zx0, zy0 = px[0, e] - ox, py[0, e] - oy
        s = -(nx[e] * zx0) - ny[e] * zy0
        if not s > S_MIN or (cull and not s <= R):
            continue
        B0 = _bearing(px, py, vid, angles, ox, oy, c, d, 0, e)
        B1 = _bearing(px, py, vid, angles, ox, oy, c, d, 1, e)
        bot = _beam(B1, inv_step, off_bot, n)
        cnt = _beam(B0, inv_step, off_top, n) - bot
        if B0 < B1:
            cnt += n
        wx, wy = nx[e] * ch + ny[e] * sh, nx[e] * sh - ny[e] * ch
        for k in range(bot + 1, bot + cnt + 1):
            dist = s / (m_x[k] * wx - m_y[k] * wy)
            if dist < out[k]:
                out[k] = dist
    for k in range(n):
        res[k] = out[k] if out[k] < out[k + n] else out[k + n]


@jit
def _nearest(zx, zy, ex, ey, ux, uy, best, check_side):
    den = ux * ey - uy * ex
    lam = zx * uy - zy * ux
    num = zx * ey - zy * ex
    if den < 0 and lam <= 0 and lam >= den and (num < 0 or not check_side):
        t = num / den
        if t < best:
            return t
    return best


@jit
def cast(ax, ay, ex, ey, nx, ny, ox, oy, ux, uy, R):
    """RayCaster.cast: dense exact casts from one origin along unit vectors (ux, uy)."""
    sel = np.empty(len(ax), dtype=np.int64)
    m = 0
    for e in range(len(ax)):
        s = -(nx[e] * (ax[e] - ox)) - ny[e] * (ay[e] - oy)
        if s > S_MIN and s <= R:
            sel[m] = e
            m += 1
    out = np.empty(len(ux))
    for r in range(len(ux)):
        best = np.inf
        for q in range(m):
            e = sel[q]
            best = _nearest(ax[e] - ox, ay[e] - oy, ex[e], ey[e], ux[r], uy[r], best, False)
        out[r] = best if best < R else R
    return out


@jit
def cast_from(ax, ay, ex, ey, ox, oy, ux, uy, R):
    """RayCaster.cast_from: dense exact casts, one origin (ox[r], oy[r]) per ray."""
    out = np.empty(len(ux))
    for r in range(len(ux)):
        best = np.inf
        for e in range(len(ax)):
            best = _nearest(ax[e] - ox[r], ay[e] - oy[r], ex[e], ey[e], ux[r], uy[r], best, True)
        out[r] = best if best < R else R
    return out


@jit
def clear(px, py, ex, ey, ox, oy, dx, dy):
    """RayCaster.clear: whether the sight line (ox, oy) + [0, 1] (dx, dy) crosses no edge."""
    for e in range(len(ex)):
        zx0, zy0 = px[0, e] - ox, py[0, e] - oy
        zx1, zy1 = px[1, e] - ox, py[1, e] - oy
        side0 = dx * zy0 - dy * zx0
        side1 = dx * zy1 - dy * zx1
        k = ex[e] * zy0 - ey[e] * zx0
        m = ex[e] * dy - ey[e] * dx
        if side0 * side1 < 0 and k * (m - k) > 0:
            return False
    return True


@jit
def wrap(a):
    """An angle in [-pi, pi) (Python's float modulo)."""
    return (a + math.pi) % TWO_PI - math.pi


@jit
def dist_point_segment(px, py, ax, ay, bx, by):
    """geometry.dist_point_segment."""
    ex, ey = bx - ax, by - ay
    dx, dy = px - ax, py - ay
    l2 = ex * ex + ey * ey
    t = 0.0 if l2 == 0.0 else min(1.0, max(0.0, (dx * ex + dy * ey) / l2))
    qx, qy = dx - t * ex, dy - t * ey
    return math.sqrt(qx * qx + qy * qy)


@jit
def _crosses_line(p0, p1, q0, q1, a0, a1, b0, b1):
    """arbiter_core.doors.crosses_line (the protocol's door rule), compiled."""
    sp = (b0 - a0) * (p1 - a1) - (b1 - a1) * (p0 - a0) > 0.0
    sq = (b0 - a0) * (q1 - a1) - (b1 - a1) * (q0 - a0) > 0.0
    if sp == sq:
        return False
    d1x, d1y = q0 - p0, q1 - p1
    d2x, d2y = b0 - a0, b1 - a1
    den = d1x * d2y - d1y * d2x
    if den == 0.0:
        return False
    u = ((a0 - p0) * d1y - (a1 - p1) * d1x) / den
    return 0.0 <= u <= 1.0


@jit
def overlaps(x, y, r, grid, starts, entries, closed_segs):
    """MazeSim._overlaps: the disc at (x, y) against the packed SegmentGrid (``grid`` =
    (1 / cell, first i, first j, cells along i, cells along j)) and the closed doors."""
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
    for s in range(closed_segs.shape[0]):
        if dist_point_segment(x, y, closed_segs[s, 0, 0], closed_segs[s, 0, 1],
                              closed_segs[s, 1, 0], closed_segs[s, 1, 1]) < r:
            return True
    return False


@jit
def update_doors(path, m, doors, closed, transit, r, closing):
    """MazeSim._update_doors over the first ``m`` points of ``path``: toggles ``transit``,
    writes the doors to close into ``closing`` (in order) and returns how many."""
    x, y = path[m - 1, 0], path[m - 1, 1]
    ddx, ddy = x - path[0, 0], y - path[0, 1]
    reach = 0.5 + math.sqrt(ddx * ddx + ddy * ddy)
    count = 0
    for i in range(doors.shape[0]):
        if closed[i]:
            continue
        a0, a1, b0, b1 = doors[i, 0, 0], doors[i, 0, 1], doors[i, 1, 0], doors[i, 1, 1]
        if not transit[i] and (min(a0, b0) - reach > x or x > max(a0, b0) + reach
                               or min(a1, b1) - reach > y or y > max(a1, b1) + reach):
            continue
        for k in range(m - 1):
            if _crosses_line(path[k, 0], path[k, 1], path[k + 1, 0], path[k + 1, 1], a0, a1, b0, b1):
                transit[i] = not transit[i]
        if transit[i] and dist_point_segment(x, y, a0, a1, b0, b1) >= r:
            transit[i] = False
            closed[i] = True
            closing[count] = i
            count += 1
    return count


@jit
def advance(x, y, th, v, omega, dt, r, grid, starts, entries, closed_segs,
            doors, closed, transit, closing):
    """MazeSim.step's motion after the noise: the arc in sub-steps no longer than r, the
    overlap test at each, then the doors. Returns (collided, x, y, theta, distance, closing)."""
    dist = abs(v) * dt
    parts = 1 if dist <= r else int(math.ceil(dist / r))
    path = np.empty((parts + 1, 2))
    path[0, 0], path[0, 1] = x, y
    m = 1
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
        if dist > 0.0 and overlaps(nx, ny, r, grid, starts, entries, closed_segs):
            return True, x, y, th, 0.0, 0
        path[m, 0], path[m, 1] = nx, ny
        m += 1
    count = 0
    if dist > 0.0 and doors.shape[0]:
        count = update_doors(path, m, doors, closed, transit, r, closing)
    return False, path[m - 1, 0], path[m - 1, 1], wrap(th + omega * dt), dist, count
