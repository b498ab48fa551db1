"""The maze's kernels (:mod:`arbiter_core.kernels`): range scans, line of sight, one physics step.

Each scan and sight kernel has a numpy oracle (``*_numpy``: a handful of numpy calls on
arrays of a few hundred elements, in real arithmetic written out, since numpy's complex
multiply may fuse a multiply and an add that no loop can match) and a compiled twin that
does the same arithmetic in the same order one edge or one ray at a time. The physics step
(:func:`advance`, :func:`overlaps`) is scalar code and its own oracle. Cosines and sines of
given angles are computed by the caller, so that both paths share them; ``math.atan2`` is
libm's, as numpy's arctan2.
"""
from __future__ import annotations

import math

import numpy as np

from arbiter_core.doors import update_doors
from arbiter_core.geometry import dist_point_segment, wrap
from arbiter_core.kernels import jitable, kernel

#: Smallest line distance for which an edge is considered (the origin on an edge's
#: line sees it edge-on: zero width).
S_MIN = 1e-12
#: No door owns these edges (every edge counts): the static walls' ``owner`` and ``closed``.
NO_OWNER = np.zeros(0, dtype=np.int64)
NO_DOORS = np.zeros(0, dtype=np.bool_)


# -- the uniform scan (a laser): per edge, the beams its bearing interval spans ------------------

def scan_uniform_numpy(px, py, nx, ny, vid, n_vertices, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot,
                       m_x, m_y, R, cull, res):
    """Evenly spaced bearings from one origin, into ``res`` (n beams). Edges (end points
    ``px``, ``py``: 2 x E; free-side normals ``nx``, ``ny``) are culled to those seen from
    their free side (and, with ``cull``, whose line is within ``R``); each edge's end-point
    bearings (``c``, ``d``: the scan centre's direction) in beam units (``inv_step``, the
    offsets ``off_top``/``off_bot`` widen the interval) give the beams it can hit; the
    hit along beam k is s / -(u_k . n) (``m_x``, ``m_y``: minus the robot-frame ray
    directions per slot; ``ch``, ``sh``: the heading), the nearest per beam wins.
    ``vid``, ``n_vertices`` serve the twin only."""
    n = len(res)
    zx, zy = px - ox, py - oy                            # end points relative to the origin
    s = -(nx * zx[0]) - ny * zy[0]                       # origin's distance from each line, free side > 0
    if cull:
        sel = np.flatnonzero((s > S_MIN) & (s <= R))
        zx, zy, s, nx, ny = zx[:, sel], zy[:, sel], s[sel], nx[sel], ny[sel]
        mask = None
    else:
        mask = s > S_MIN                                 # hits beyond R are clipped below
    B = np.arctan2(zy * c - zx * d, zx * c + zy * d)     # in (-pi, pi]; row 0 = end a, row 1 = end b
    behind = B[0] < B[1]                                 # seen from the free side a is CCW of b, so
    B *= inv_step                                        # a < b means the interval wraps round the back
    B[0] += off_top                                      # beam units: beam k at k
    B[1] += off_bot
    np.floor(B, out=B)
    np.maximum(B, -1.0, out=B)
    np.minimum(B, n - 1.0, out=B)
    K = B.astype(np.intp)
    top, bot = K[0], K[1]
    # beams bot+1 .. top; round the back: bot+1 .. n-1, then n .. n+top (slot k+n is beam k)
    cnt = top - bot
    cnt += behind * n
    if mask is not None:
        cnt *= mask
    first = cnt.cumsum()
    total = int(first[-1]) if len(first) else 0
    if not total:
        res[:] = R
        return
    first -= cnt
    first -= bot
    slot = np.arange(1, total + 1)
    slot -= first.repeat(cnt)
    wx, wy = nx * ch + ny * sh, nx * sh - ny * ch        # conj(n) in the robot frame
    dist = s.repeat(cnt)
    dist /= m_x[slot] * wx.repeat(cnt) - m_y[slot] * wy.repeat(cnt)   # s / -(u . n)
    out = np.full(2 * n, R)
    np.minimum.at(out, slot, dist)
    np.minimum(out[:n], out[n:], out=res)


@jitable
def _beam(B: float, inv_step: float, offset: float, n: int) -> int:
    k = math.floor(B * inv_step + offset)
    if k < -1.0:
        k = -1.0
    if k > n - 1.0:
        k = n - 1.0
    return int(k)


@jitable
def _bearing(px, py, vid, angles, ox, oy, c, d, end, e):
    """The bearing (atan2) of edge e's end point from the origin, the scan centre along +x;
    computed once per vertex (``vid``: each end point's vertex) and kept in ``angles``."""
    v = vid[end, e]
    B = angles[v]
    if B != B:
        zx, zy = px[end, e] - ox, py[end, e] - oy
        B = angles[v] = math.atan2(zy * c - zx * d, zx * c + zy * d)
    return B


@jitable
def scan_edges(px, py, nx, ny, vid, n_vertices, owner, closed, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot,
               m_x, m_y, R, cull, out):
    """The edge loop of :func:`scan_uniform` into ``out`` (2n slots, the nearest hit so far):
    per edge, the beams its bearing interval spans (slots k and k + n are beam k). With
    ``owner`` (each edge's door), only the edges of doors ``closed`` count."""
    n = len(out) // 2
    angles = np.full(n_vertices, np.nan)
    for e in range(len(nx)):
        if len(owner) and not closed[owner[e]]:
            continue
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


@kernel(oracle=scan_uniform_numpy)
def scan_uniform(px, py, nx, ny, vid, n_vertices, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot,
                 m_x, m_y, R, cull, res):
    """:func:`scan_uniform_numpy` one edge at a time (:func:`scan_edges`), then the nearer of
    each beam's two slots. (Arrays are passed in rather than returned: boxing a new array
    costs more than the arithmetic.)"""
    n = len(res)
    out = np.full(2 * n, R)
    scan_edges(px, py, nx, ny, vid, n_vertices, NO_OWNER, NO_DOORS, ox, oy, c, d, ch, sh, inv_step, off_top,
               off_bot, m_x, m_y, R, cull, out)
    for k in range(n):
        res[k] = out[k] if out[k] < out[k + n] else out[k + n]


# -- dense exact casts (a sonar, a few rays) -----------------------------------------------------

def _nearest_numpy(zx, zy, ex, ey, ux, uy, R, check_side):
    """Per ray (rows), the nearest hit on the edges (columns), at most R.

    Seen from the free side cross(z1, e) < 0, so a hit needs cross(u, e) < 0 and the
    hit's position along the edge, cross(z1, u) / cross(u, e), in [0, 1]."""
    den = ux * ey - uy * ex                              # cross(u, e)
    lam = zx * uy - zy * ux                              # cross(z1, u)
    num = zx * ey - zy * ex                              # cross(z1, e)
    hit = (den < 0) & (lam <= 0) & (lam >= den)
    if check_side:
        hit &= num < 0                                   # the ray's origin sees the free side
    t = np.divide(num, den, out=np.full(den.shape, np.inf), where=hit)
    return np.minimum(t.min(axis=1, initial=np.inf), R)


@jitable
def _nearest(zx, zy, ex, ey, ux, uy, best, check_side):
    den = ux * ey - uy * ex
    lam = zx * uy - zy * ux
    num = zx * ey - zy * ex
    if den < 0 and lam <= 0 and lam >= den and (num < 0 or not check_side):
        t = num / den
        if t < best:
            return t
    return best


def cast_numpy(ax, ay, ex, ey, nx, ny, ox, oy, ux, uy, R):
    """Dense exact casts from one origin along unit vectors (ux, uy) against the edges
    (start points ``ax``, ``ay``; vectors ``ex``, ``ey``) whose line is within ``R`` on its
    free side."""
    zx, zy = ax - ox, ay - oy
    s = -(nx * zx) - ny * zy
    sel = np.flatnonzero((s > S_MIN) & (s <= R))
    zx, zy = zx[sel], zy[sel]
    return _nearest_numpy(zx[None, :], zy[None, :], ex[sel], ey[sel], ux[:, None], uy[:, None], R, False)


@kernel(oracle=cast_numpy)
def cast(ax, ay, ex, ey, nx, ny, ox, oy, ux, uy, R):
    """:func:`cast_numpy` one ray at a time."""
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


def cast_from_numpy(ax, ay, ex, ey, ox, oy, ux, uy, R):
    """Dense exact casts, one origin (ox[r], oy[r]) per ray, each seeing an edge only from
    its free side."""
    zx = ax[None, :] - ox[:, None]                       # rays x edges
    zy = ay[None, :] - oy[:, None]
    return _nearest_numpy(zx, zy, ex, ey, ux[:, None], uy[:, None], R, True)


@jitable
def nearest_from(ax, ay, ex, ey, owner, closed, ox, oy, ux, uy, best):
    """The edge loop of :func:`cast_from` into ``best`` (per ray, the nearest hit so far);
    with ``owner`` (each edge's door), only the edges of doors ``closed`` count."""
    for r in range(len(ux)):
        b = best[r]
        for e in range(len(ax)):
            if len(owner) and not closed[owner[e]]:
                continue
            b = _nearest(ax[e] - ox[r], ay[e] - oy[r], ex[e], ey[e], ux[r], uy[r], b, True)
        best[r] = b


@kernel(oracle=cast_from_numpy)
def cast_from(ax, ay, ex, ey, ox, oy, ux, uy, R):
    """:func:`cast_from_numpy` one ray at a time (:func:`nearest_from`)."""
    best = np.full(len(ux), np.inf)
    nearest_from(ax, ay, ex, ey, NO_OWNER, NO_DOORS, ox, oy, ux, uy, best)
    out = np.empty(len(ux))
    for r in range(len(ux)):
        out[r] = best[r] if best[r] < R else R
    return out


# -- line of sight -----------------------------------------------------------------------------

def clear_numpy(px, py, ex, ey, ox, oy, dx, dy):
    """Whether the sight line (ox, oy) + [0, 1] (dx, dy) crosses no edge: they cross when
    each one's ends lie strictly either side of the other."""
    zx, zy = px - ox, py - oy
    side = dx * zy - dy * zx                             # each end point's side of the sight line
    k = ex * zy[0] - ey * zx[0]                          # cross(e, z1): the origin's side of each edge
    m = ex * dy - ey * dx                                # cross(e, d)
    return not np.any((side[0] * side[1] < 0) & (k * (m - k) > 0))


@jitable
def clear_edges(px, py, ex, ey, owner, closed, ox, oy, dx, dy):
    """The edge loop of :func:`clear`; with ``owner`` (each edge's door), only the edges of
    doors ``closed`` count."""
    for e in range(len(ex)):
        if len(owner) and not closed[owner[e]]:
            continue
        zx0, zy0 = px[0, e] - ox, py[0, e] - oy
        zx1, zy1 = px[1, e] - ox, py[1, e] - oy
        side0 = dx * zy0 - dy * zx0
        side1 = dx * zy1 - dy * zx1
        k = ex[e] * zy0 - ey[e] * zx0
        m = ex[e] * dy - ey[e] * dx
        if side0 * side1 < 0 and k * (m - k) > 0:
            return False
    return True


@kernel(oracle=clear_numpy)
def clear(px, py, ex, ey, ox, oy, dx, dy):
    """:func:`clear_numpy` one edge at a time (:func:`clear_edges`)."""
    return clear_edges(px, py, ex, ey, NO_OWNER, NO_DOORS, ox, oy, dx, dy)


# -- the physics step ---------------------------------------------------------------------------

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
