"""The maze's kernels (:mod:`arbiter_core.kernels`): range scans, line of sight, one physics step.

Each scan and sight kernel has a numpy oracle (``*_numpy``: a handful of numpy calls on
arrays of a few hundred elements, in real arithmetic written out, since numpy's complex
multiply may fuse a multiply and an add that no loop can match) and a compiled twin that
does the same arithmetic in the same order one edge or one ray at a time. The physics step
(:func:`advance`, :func:`overlaps`) lives in :mod:`arbiter_maze.motion`. Cosines and sines of
given angles are computed by the caller, so that both paths share them; ``math.atan2`` is
libm's, as numpy's arctan2.
"""
from __future__ import annotations

import math

import numpy as np

from arbiter_core.kernels import jitable, kernel

from .motion import advance, overlaps  # noqa: F401 - the physics step, with the other kernels

#: Smallest line distance for which an edge is considered (the origin on an edge's
#: line sees it edge-on: zero width).
S_MIN = 1e-12
#: The relative slack on a line distance that bounds an edge's hits from below (rounding of s / -(u . n)).
BOUND_SLACK = 1e-12
TWO_PI = 2.0 * math.pi
#: The widening of a bearing interval in beams (raycast.EPS_BEAM): off_top is (n - 1) / 2 + this.
EPS_BEAM_K = 1e-9


# The edge sets the kernels take (:class:`arbiter_maze.raycast.EdgeSet`): a tuple (F, I, nv):
# F (8 x E) holds the end points' x (rows 0, 1) and y (2, 3), the free-side normal (4, 5) and the
# edge vector (6, 7); I (3 x E) each end point's vertex (0, 1) and the edge's door (2; -1 for a
# wall); nv the number of vertices. A door's edges count while the door is ``closed``.
# The walls' index (:func:`arbiter_maze.raycast.edge_index`): (origin and 1 / cell, cells along
# x and y, per cell the walls in order of their distance from it, per (cell, wall) rows 0-3 of
# the distance, the farthest end, the bearing hull's start and width).


@jitable
def edge_arrays(edges):
    """(px, py, nx, ny, ex, ey, vid, n_vertices, owner) of an edge set: views of its arrays."""
    F, I, nv = edges
    return F[0:2], F[2:4], F[4], F[5], F[6], F[7], I[0:2], nv, I[2]


def _active(walls, doors, closed):
    """The walls and the closed doors' edges as one set of arrays (the oracles' view)."""
    d = edge_arrays(doors)
    keep = closed[d[8]] if len(d[8]) else np.zeros(0, dtype=bool)
    return tuple(np.concatenate([w, v[..., keep]], axis=-1) for w, v in zip(edge_arrays(walls)[:6], d[:6]))


# -- the uniform scan (a laser): per edge, the beams its bearing interval spans ------------------

def scan_uniform_numpy(walls, index, doors, closed, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot,
                       m_x, m_y, R, cull, res):
    """Evenly spaced bearings from one origin, into ``res`` (n beams). Edges are culled to
    those seen from their free side (and, with ``cull``, whose line is within ``R``); each
    edge's end-point bearings (``c``, ``d``: the scan centre's direction) in beam units
    (``inv_step``, the offsets ``off_top``/``off_bot`` widen the interval) give the beams it
    can hit; the hit along beam k is s / -(u_k . n) (``m_x``, ``m_y``: minus the robot-frame
    ray directions per slot; ``ch``, ``sh``: the heading), the nearest per beam wins. The
    walls' ``index`` serves the twin only."""
    px, py, nx, ny, _, _ = _active(walls, doors, closed)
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
def _bearing(F, I, angles, ox, oy, c, d, end, e):
    """The bearing (atan2) of edge e's end point from the origin, the scan centre along +x;
    computed once per vertex (``I``'s rows 0, 1: each end point's vertex) and kept in ``angles``."""
    v = I[end, e]
    zx, zy = F[end, e] - ox, F[2 + end, e] - oy
    B = angles[v]
    if B != B:
        B = math.atan2(zy * c - zx * d, zx * c + zy * d)
    angles[v] = B
    return B


@jitable
def divide(s, den):
    """s / den as numpy divides it (a zero ``den`` gives an infinity of its sign; ``s`` > 0).
    Without the ZeroDivisionError path of ``/`` numba prunes the reference counting of its
    caller's arrays (an atomic increment and decrement per array and call)."""
    return s / den if den != 0.0 else math.copysign(math.inf, den)


@jitable
def _scan_edge(F, I, e, s, angles, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot, m_x, m_y, out):
    """Edge e (line distance ``s`` from the origin) into ``out``: the beams its bearing interval
    spans, the nearer hit per beam. ``out`` has the oracle's 2n slots (k and k + n are beam k),
    of which the twin writes only the first n (a minimum is the same whichever slot held a
    hit; one slot per beam halves what the culling reads); the rest stay at R."""
    n = len(out) // 2
    B0 = _bearing(F, I, angles, ox, oy, c, d, 0, e)
    B1 = _bearing(F, I, angles, ox, oy, c, d, 1, e)
    bot = _beam(B1, inv_step, off_bot, n)
    cnt = _beam(B0, inv_step, off_top, n) - bot
    if B0 < B1:
        cnt += n
    nx, ny = F[4, e], F[5, e]
    wx, wy = nx * ch + ny * sh, nx * sh - ny * ch
    last = bot + cnt
    for k in range(bot + 1, (last if last < n else n - 1) + 1):
        dist, near = divide(s, m_x[k] * wx - m_y[k] * wy), out[k]
        out[k] = dist if dist < near else near
    for k in range(n, last + 1):
        dist, near = divide(s, m_x[k] * wx - m_y[k] * wy), out[k - n]
        out[k - n] = dist if dist < near else near


@jitable
def _line_distance(F, e, ox, oy):
    return -(F[4, e] * (F[0, e] - ox)) - F[5, e] * (F[2, e] - oy)


@jitable
def _farthest(out):
    """The largest hit over the beams (the first half of ``out``): no edge whose hits are all
    farther can change the scan."""
    far = 0.0
    for k in range(len(out) // 2):
        far = out[k] if out[k] > far else far
    return far


#: An edge's bearings are widened by at most this many beam spacings (the scan's EPS_BEAM,
#: doubled for the rounding of atan2 and floor): the bound on how far beyond its ends it is hit.
WIDENING = 2e-9
#: Processed edges between two recomputations of the farthest beam (a stale one is larger: safe).
REFRESH = 8
#: Line distance (m) from which an edge's lower bound takes the grid's largest reach in place of
#: its own (:func:`_reach_slack`): no division per edge; nearer lines take :func:`_lower_bound`.
S_SAFE = 1e-4


@jitable
def _lower_bound(s, bound, reach, inv_step):
    """A lower bound on every hit distance of an edge whose line is ``s`` from the origin and
    whose segment is at least ``bound`` away and its ends at most ``reach``: s / -(u . n) >= s;
    a beam through the segment hits at least ``bound`` away, one widened past an end (by an
    angle eps) at least bound (1 - eps reach / s)."""
    lb = s * (1.0 - BOUND_SLACK)
    seg = bound * (1.0 - divide(WIDENING * reach, inv_step * s)) - BOUND_SLACK
    return seg if seg > lb else lb


@jitable
def _reach_slack(gf, gi, inv_step):
    """The largest ``WIDENING reach / (inv_step s)`` of :func:`_lower_bound` over the walls whose
    line is at least S_SAFE from the origin: an end and the origin's cell lie in the grid, so
    ``reach`` (half the cell's diagonal beyond the farther end) is under its diagonal plus a cell."""
    reach = divide(math.hypot(gi[0], gi[1]) + 2.0, gf[2])
    return divide(WIDENING * reach, inv_step * S_SAFE) * (1.0 + 1e-6)


@jitable
def _relative(start, a):
    """``start - a`` wrapped into [-pi, pi] (both from atan2, so at most 3 pi apart)."""
    rel = start - a
    if rel < -math.pi:
        rel += TWO_PI
    if rel < -math.pi:
        rel += TWO_PI
    if rel > math.pi:
        rel -= TWO_PI
    return rel


@jitable
def _hidden(out, lb, start, width, a, inv_step, half):
    """Whether every beam the bearing hull [start, start + width] (world frame) can reach
    already holds a hit nearer than ``lb``: then the edge cannot change the scan."""
    if width != width:
        return False
    n = len(out) // 2
    rel = _relative(start, a)
    if rel + width > math.pi:
        return False
    k0 = int(math.floor(rel * inv_step + half)) - 1
    k1 = int(math.floor((rel + width) * inv_step + half)) + 2
    k0 = 0 if k0 < 0 else k0
    k1 = n - 1 if k1 > n - 1 else k1
    for k in range(k0, k1 + 1):
        if not out[k] < lb:
            return False
    return True


@jitable
def scan_walls(walls, index, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot, m_x, m_y, R, cull, out):
    """The walls into ``out``, nearest first by the index of the origin's cell. An edge none of
    whose hits can be nearer than what its beams already hold (a lower bound on its hits
    against the farthest beam, or against the beams its cell's bearing hull reaches) is passed
    over without its bearings (the atan2s that cost most): the same minimum as every edge in
    order, so the same bits. The walls sorted by their distance from the cell, that distance
    only grows: once it is beyond the farthest beam, only lines within S_SAFE are looked at."""
    gf, gi, order, IF = index
    F, I, nv = walls
    E = F.shape[1]
    angles = np.full(nv, np.nan)
    i = math.floor((ox - gf[0]) * gf[2])
    j = math.floor((oy - gf[1]) * gf[2])
    indexed = order.shape[1] == E and 0 <= i < gi[0] and 0 <= j < gi[1]
    row = int(i * gi[1] + j) if indexed else 0
    a, half = math.atan2(d, c), off_top - EPS_BEAM_K
    keep = 1.0 - _reach_slack(gf, gi, inv_step) if indexed else 0.0
    far, since, beyond = R, 0, False
    for q in range(E):
        e = order[row, q] if indexed else q
        s = _line_distance(F, e, ox, oy)
        if not s > S_MIN or (cull and not s <= R):
            continue
        if indexed:
            if s >= S_SAFE:
                if beyond:
                    continue
                lb = IF[0, row, q] * keep - BOUND_SLACK
                lb = lb if lb > s * (1.0 - BOUND_SLACK) else s * (1.0 - BOUND_SLACK)
            else:
                lb = _lower_bound(s, IF[0, row, q], IF[1, row, q], inv_step)
            if since >= REFRESH and lb <= far:
                far, since = _farthest(out), 0
            if lb > far:
                beyond = beyond or IF[0, row, q] * keep - BOUND_SLACK > far
                continue
            if _hidden(out, lb, IF[2, row, q], IF[3, row, q], a, inv_step, half):
                continue
        _scan_edge(F, I, e, s, angles, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot, m_x, m_y, out)
        since += 1


@jitable
def scan_doors(doors, closed, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot, m_x, m_y, R, cull, out):
    """The closed doors' edges into ``out``, in order (nothing to allocate while every door is open)."""
    if not np.any(closed):
        return
    F, I, nv = doors
    angles = np.full(nv, np.nan)
    for e in range(F.shape[1]):
        if not closed[I[2, e]]:
            continue
        s = _line_distance(F, e, ox, oy)
        if s > S_MIN and not (cull and not s <= R):
            _scan_edge(F, I, e, s, angles, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot, m_x, m_y, out)


@kernel(oracle=scan_uniform_numpy)
def scan_uniform(walls, index, doors, closed, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot,
                 m_x, m_y, R, cull, res):
    """:func:`scan_uniform_numpy` one edge at a time (:func:`scan_walls`, :func:`scan_doors`,
    which leave the second half of their buffer at R). (Arrays are passed in rather than
    returned: boxing a new array costs more than the arithmetic.)"""
    n = len(res)
    out = np.full(2 * n, R)
    scan_walls(walls, index, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot, m_x, m_y, R, cull, out)
    scan_doors(doors, closed, ox, oy, c, d, ch, sh, inv_step, off_top, off_bot, m_x, m_y, R, cull, out)
    res[:] = out[:n]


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


def cast_numpy(walls, doors, closed, ox, oy, ux, uy, R):
    """Dense exact casts from one origin along unit vectors (ux, uy) against the edges whose
    line is within ``R`` on its free side."""
    px, py, nx, ny, ex, ey = _active(walls, doors, closed)
    zx, zy = px[0] - ox, py[0] - oy
    s = -(nx * zx) - ny * zy
    sel = np.flatnonzero((s > S_MIN) & (s <= R))
    zx, zy = zx[sel], zy[sel]
    return _nearest_numpy(zx[None, :], zy[None, :], ex[sel], ey[sel], ux[:, None], uy[:, None], R, False)


@jitable
def _cast_edges(edges, closed, ox, oy, ux, uy, R, best):
    px, py, nx, ny, ex, ey, _, _, owner = edge_arrays(edges)
    for e in range(len(nx)):
        if owner[e] >= 0 and not closed[owner[e]]:
            continue
        s = -(nx[e] * (px[0, e] - ox)) - ny[e] * (py[0, e] - oy)
        if s > S_MIN and s <= R:
            for r in range(len(ux)):
                best[r] = _nearest(px[0, e] - ox, py[0, e] - oy, ex[e], ey[e], ux[r], uy[r], best[r], False)


@kernel(oracle=cast_numpy)
def cast(walls, doors, closed, ox, oy, ux, uy, R):
    """:func:`cast_numpy` one edge at a time."""
    best = np.full(len(ux), np.inf)
    _cast_edges(walls, closed, ox, oy, ux, uy, R, best)
    _cast_edges(doors, closed, ox, oy, ux, uy, R, best)
    for r in range(len(ux)):
        best[r] = best[r] if best[r] < R else R
    return best


def cast_from_numpy(walls, doors, closed, ox, oy, ux, uy, R):
    """Dense exact casts, one origin (ox[r], oy[r]) per ray, each seeing an edge only from
    its free side."""
    px, py, _, _, ex, ey = _active(walls, doors, closed)
    zx = px[0][None, :] - ox[:, None]                    # rays x edges
    zy = py[0][None, :] - oy[:, None]
    return _nearest_numpy(zx, zy, ex, ey, ux[:, None], uy[:, None], R, True)


@jitable
def nearest_from(edges, closed, ox, oy, ux, uy, best):
    """The edge loop of :func:`cast_from` into ``best`` (per ray, the nearest hit so far)."""
    px, py, _, _, ex, ey, _, _, owner = edge_arrays(edges)
    for r in range(len(ux)):
        b = best[r]
        for e in range(len(ex)):
            if owner[e] >= 0 and not closed[owner[e]]:
                continue
            b = _nearest(px[0, e] - ox[r], py[0, e] - oy[r], ex[e], ey[e], ux[r], uy[r], b, True)
        best[r] = b


@kernel(oracle=cast_from_numpy)
def cast_from(walls, doors, closed, ox, oy, ux, uy, R):
    """:func:`cast_from_numpy` one ray at a time (:func:`nearest_from`)."""
    best = np.full(len(ux), np.inf)
    nearest_from(walls, closed, ox, oy, ux, uy, best)
    nearest_from(doors, closed, ox, oy, ux, uy, best)
    for r in range(len(ux)):
        best[r] = best[r] if best[r] < R else R
    return best


# -- line of sight -----------------------------------------------------------------------------

def clear_numpy(walls, doors, closed, ox, oy, dx, dy):
    """Whether the sight line (ox, oy) + [0, 1] (dx, dy) crosses no edge: they cross when
    each one's ends lie strictly either side of the other."""
    px, py, _, _, ex, ey = _active(walls, doors, closed)
    zx, zy = px - ox, py - oy
    side = dx * zy - dy * zx                             # each end point's side of the sight line
    k = ex * zy[0] - ey * zx[0]                          # cross(e, z1): the origin's side of each edge
    m = ex * dy - ey * dx                                # cross(e, d)
    return not np.any((side[0] * side[1] < 0) & (k * (m - k) > 0))


@jitable
def clear_edges(edges, closed, ox, oy, dx, dy):
    """The edge loop of :func:`clear`."""
    px, py, _, _, ex, ey, _, _, owner = edge_arrays(edges)
    for e in range(len(ex)):
        if owner[e] >= 0 and not closed[owner[e]]:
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
def clear(walls, doors, closed, ox, oy, dx, dy):
    """:func:`clear_numpy` one edge at a time (:func:`clear_edges`)."""
    return clear_edges(walls, closed, ox, oy, dx, dy) and clear_edges(doors, closed, ox, oy, dx, dy)
