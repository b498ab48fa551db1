"""Range scans: rays from a point against a fixed set of one-sided edges.

The fast path (evenly spaced bearings over at most 180 degrees, i.e. any laser) works
per *edge*, not per ray:

1. Back-face culling. An edge is seen only from its free (right) side: ``s = n . (o - a)``
   (the signed distance of the origin from the edge's line along its free-side normal)
   must be positive; in big worlds (more than ``CULL_ABOVE`` edges) the edges are also
   culled to those whose line is within range. Seen from the front, an edge subtends a
   bearing interval narrower than 180 degrees.
2. Angular culling. The interval's ends, in units of the beam spacing, give the first
   and last beam that can hit the edge, so only those (beam, edge) pairs are formed:
   on average a few per beam instead of one per beam and edge.
3. For a pair, the hit distance along unit ray u is ``s / -(u . n)``; the nearest per
   beam wins (``np.minimum.at``).

Everything is a handful of numpy calls on arrays of a few hundred elements, in real
arithmetic written out (numpy's complex multiply may fuse a multiply and an add, which
no compiled kernel can match everywhere). Bearings that are not evenly spaced, wider
than 180 degrees or few (a sonar's cone, a line of sight) use the dense exact
ray-segment test instead.

With compiled kernels (:mod:`arbiter_core.kernels`) each method runs the matching
kernel of :mod:`arbiter_maze.kernels`, which does the same arithmetic in the same
order one edge at a time; the numpy code here is its oracle.
"""
from __future__ import annotations

import math

import numpy as np

from arbiter_core.kernels import COMPILED

from . import kernels

#: Smallest line distance for which an edge is considered (the origin on an edge's
#: line sees it edge-on: zero width).
S_MIN = kernels.S_MIN
#: Widening of each edge's bearing interval, in beam spacings, so that a beam through a
#: shared vertex is tested against both edges despite rounding (1e-9 of 1 degree is
#: 1.7e-11 rad: a hit at most 1.4e-10 m beyond a vertex at 8 m).
EPS_BEAM = 1e-9
#: Above this many edges, cull to the candidates before the angular step.
CULL_ABOVE = 400


class _UniformPlan:
    """Precomputed data for evenly spaced bearings over at most 180 degrees."""

    __slots__ = ("n", "inv_step", "offsets", "centre", "m_x", "m_y", "reverse", "_template")

    def __init__(self, b: np.ndarray, step: float):
        self.reverse = step < 0
        if self.reverse:
            b, step = b[::-1], -step
        n = len(b)
        self.n = n
        self.inv_step = 1.0 / step
        half = 0.5 * (n - 1)
        # row 0 (the interval's top) is widened up, row 1 (its bottom) down
        self.offsets = np.array([[half + EPS_BEAM], [half - EPS_BEAM]])
        self.centre = 0.5 * (float(b[0]) + float(b[-1]))
        # minus the robot-frame ray directions, per slot (see _scan_uniform)
        self.m_x = np.concatenate([-np.cos(b), -np.cos(b)])
        self.m_y = np.concatenate([-np.sin(b), -np.sin(b)])
        self._template = np.zeros(2 * n)

    def full(self, value: float) -> np.ndarray:
        """A fresh array of 2n slots holding ``value``."""
        if self._template[0] != value:
            self._template = np.full(2 * self.n, value)
        return self._template.copy()


#: Fewer rays than this are cast densely (cheaper than the per-edge set-up).
DENSE_BELOW = 16


def _make_plan(b: np.ndarray):
    if b.ndim != 1 or len(b) < DENSE_BELOW:
        return None
    d = np.diff(b)
    step = float(d[0])
    if step == 0.0 or not np.all(np.abs(d - step) <= 1e-12) or abs(float(b[-1] - b[0])) > math.pi + 1e-12:
        return None
    return _UniformPlan(b, step)


class RayCaster:
    """Ray casts against ``edges`` (``E x 2 x 2``, solid on the left of a->b)."""

    def __init__(self, edges: np.ndarray):
        edges = np.asarray(edges, dtype=float).reshape(-1, 2, 2)
        e = edges[:, 1] - edges[:, 0]
        length = np.hypot(e[:, 0], e[:, 1])
        keep = length > 0
        edges, e, length = edges[keep], e[keep], length[keep]
        self.edges = edges
        self._px = np.ascontiguousarray(edges[:, :, 0].T)      # 2 x E: end a, end b
        self._py = np.ascontiguousarray(edges[:, :, 1].T)
        self._ex = self._px[1] - self._px[0]                   # edge vectors a -> b
        self._ey = self._py[1] - self._py[0]
        self._nx = e[:, 1] / length                            # right-hand normal: the free side
        self._ny = -e[:, 0] / length
        # each end point's vertex (equal bits, equal vertex): the kernel's atan2 once per vertex
        bits = np.ascontiguousarray(np.stack([self._px, self._py], axis=-1)).view(np.int64).reshape(-1, 2)
        _, vid = np.unique(bits, axis=0, return_inverse=True)
        self._vid = np.ascontiguousarray(vid.reshape(2, -1), dtype=np.int64)
        self._n_vertices = int(vid.max()) + 1 if len(vid) else 0
        self._plans: dict[bytes, _UniformPlan | None] = {}
        self._last: tuple[np.ndarray | None, _UniformPlan | None] = (None, None)

    def __len__(self) -> int:
        return len(self.edges)

    def _plan(self, b: np.ndarray) -> _UniformPlan | None:
        last, plan = self._last
        if b is last:                       # the same read-only array as last time (a laser's bearings)
            return plan
        if not b.flags.writeable and b.flags.owndata:
            plan = self._plan_of(b)
            self._last = (b, plan)
            return plan
        return self._plan_of(b)

    def _plan_of(self, b: np.ndarray) -> _UniformPlan | None:
        key = b.tobytes()
        try:
            return self._plans[key]
        except KeyError:
            if len(self._plans) > 64:
                self._plans.clear()
            plan = self._plans[key] = _make_plan(b)
            return plan

    def scan(self, ox: float, oy: float, heading: float, bearings: np.ndarray, max_range: float) -> np.ndarray:
        """Distances from (ox, oy) along ``heading + bearings`` to the first edge, at most ``max_range``."""
        b = np.asarray(bearings, dtype=float)
        plan = self._plan(b) if b.ndim == 1 else None
        if plan is None:
            return self.cast(ox, oy, b.ravel() + heading, max_range).reshape(b.shape)
        if COMPILED:
            a = heading + plan.centre
            out = np.empty(plan.n)
            kernels.scan_uniform(
                self._px, self._py, self._nx, self._ny, self._vid, self._n_vertices, float(ox), float(oy),
                math.cos(a), math.sin(a),
                math.cos(heading), math.sin(heading), plan.inv_step, plan.offsets[0, 0], plan.offsets[1, 0],
                plan.m_x, plan.m_y, float(max_range), len(self._nx) > CULL_ABOVE, out)
        else:
            out = self._scan_uniform(ox, oy, heading, plan, float(max_range))
        return out[::-1].copy() if plan.reverse else out

    def _scan_uniform(self, ox: float, oy: float, heading: float, plan: _UniformPlan, R: float) -> np.ndarray:
        n = plan.n
        if not len(self.edges):
            return np.full(n, R)
        zx, zy = self._px - ox, self._py - oy                # end points relative to the origin
        nx, ny = self._nx, self._ny
        s = -(nx * zx[0]) - ny * zy[0]                        # origin's distance from each line, free side > 0
        if len(s) > CULL_ABOVE:
            sel = np.flatnonzero((s > S_MIN) & (s <= R))
            zx, zy, s, nx, ny = zx[:, sel], zy[:, sel], s[sel], nx[sel], ny[sel]
            mask = None
        else:
            mask = s > S_MIN                                  # hits beyond R are clipped below
        a = heading + plan.centre
        c, d = math.cos(a), math.sin(a)                       # scan centre along +x
        B = np.arctan2(zy * c - zx * d, zx * c + zy * d)      # in (-pi, pi]; row 0 = end a, row 1 = end b
        behind = B[0] < B[1]                                  # seen from the free side a is CCW of b, so
        B *= plan.inv_step                                    # a < b means the interval wraps round the back
        B += plan.offsets                                     # beam units: beam k at k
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
            return np.full(n, R)
        first -= cnt
        first -= bot
        slot = np.arange(1, total + 1)
        slot -= first.repeat(cnt)
        ch, sh = math.cos(heading), math.sin(heading)         # conj(n) in the robot frame
        wx, wy = nx * ch + ny * sh, nx * sh - ny * ch
        dist = s.repeat(cnt)
        dist /= plan.m_x[slot] * wx.repeat(cnt) - plan.m_y[slot] * wy.repeat(cnt)   # s / -(u . n)
        out = plan.full(R)
        np.minimum.at(out, slot, dist)
        return np.minimum(out[:n], out[n:])

    def cast(self, ox: float, oy: float, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Exact dense ray casts from (ox, oy) along world ``angles`` (any spacing)."""
        angles = np.asarray(angles, dtype=float).ravel()
        R = float(max_range)
        if not len(self.edges) or not len(angles):
            return np.full(angles.shape, R)
        ux, uy = np.cos(angles), np.sin(angles)
        if COMPILED:
            return kernels.cast(self._px[0], self._py[0], self._ex, self._ey, self._nx, self._ny,
                                float(ox), float(oy), ux, uy, R)
        zx, zy = self._px[0] - ox, self._py[0] - oy
        s = -(self._nx * zx) - self._ny * zy
        sel = np.flatnonzero((s > S_MIN) & (s <= R))
        zx, zy, ex, ey = zx[sel], zy[sel], self._ex[sel], self._ey[sel]
        return self._nearest(zx[None, :], zy[None, :], ex, ey, ux[:, None], uy[:, None], R, False)

    @staticmethod
    def _nearest(zx, zy, ex, ey, ux, uy, R: float, check_side: bool) -> np.ndarray:
        """Per ray (rows), the nearest hit on the edges (columns), at most R.

        Seen from the free side cross(z1, e) < 0, so a hit needs cross(u, e) < 0 and
        the hit's position along the edge, cross(z1, u) / cross(u, e), in [0, 1]."""
        den = ux * ey - uy * ex                               # cross(u, e)
        lam = zx * uy - zy * ux                               # cross(z1, u)
        num = zx * ey - zy * ex                               # cross(z1, e)
        hit = (den < 0) & (lam <= 0) & (lam >= den)
        if check_side:
            hit &= num < 0                                    # the ray's origin sees the free side
        t = np.divide(num, den, out=np.full(den.shape, np.inf), where=hit)
        return np.minimum(t.min(axis=1, initial=np.inf), R)

    def cast_from(self, origins: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Exact dense ray casts, one origin (complex x + iy) per world angle."""
        o = np.asarray(origins, dtype=complex).ravel()
        ox, oy = np.ascontiguousarray(o.real), np.ascontiguousarray(o.imag)
        angles = np.asarray(angles, dtype=float).ravel()
        R = float(max_range)
        if not len(self.edges) or not len(angles):
            return np.full(angles.shape, R)
        ux, uy = np.cos(angles), np.sin(angles)
        if COMPILED:
            return kernels.cast_from(self._px[0], self._py[0], self._ex, self._ey, ox, oy, ux, uy, R)
        zx = self._px[0][None, :] - ox[:, None]               # rays x edges
        zy = self._py[0][None, :] - oy[:, None]
        return self._nearest(zx, zy, self._ex, self._ey, ux[:, None], uy[:, None], R, True)

    def clear(self, ox: float, oy: float, tx: float, ty: float) -> bool:
        """Whether the straight line from (ox, oy) to (tx, ty) crosses no edge (touching
        an edge's end or ending on an edge does not count as crossing)."""
        if not len(self.edges):
            return True
        dx, dy = tx - ox, ty - oy
        if COMPILED:
            return kernels.clear(self._px, self._py, self._ex, self._ey, float(ox), float(oy), dx, dy)
        zx, zy = self._px - ox, self._py - oy
        side = dx * zy - dy * zx                              # each end point's side of the sight line
        k = self._ex * zy[0] - self._ey * zx[0]               # cross(e, z1): the origin's side of each edge
        m = self._ex * dy - self._ey * dx                     # cross(e, d)
        # the sight line and an edge cross when each one's ends lie strictly either side of the other
        return not np.any((side[0] * side[1] < 0) & (k * (m - k) > 0))
