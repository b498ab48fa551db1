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

The arithmetic is in :mod:`arbiter_maze.kernels` (a numpy oracle and a compiled twin per
cast); this module prepares what the kernels take. Bearings that are not evenly spaced,
wider than 180 degrees or few (a sonar's cone, a line of sight) use the dense exact
ray-segment test instead.
"""
from __future__ import annotations

import math

import numpy as np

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

    __slots__ = ("n", "inv_step", "off_top", "off_bot", "centre", "m_x", "m_y", "reverse")

    def __init__(self, b: np.ndarray, step: float):
        self.reverse = step < 0
        if self.reverse:
            b, step = b[::-1], -step
        n = len(b)
        self.n = n
        self.inv_step = 1.0 / step
        half = 0.5 * (n - 1)
        # the interval's top is widened up, its bottom down
        self.off_top, self.off_bot = half + EPS_BEAM, half - EPS_BEAM
        self.centre = 0.5 * (float(b[0]) + float(b[-1]))
        # minus the robot-frame ray directions, per slot (see kernels.scan_uniform_numpy)
        self.m_x = np.concatenate([-np.cos(b), -np.cos(b)])
        self.m_y = np.concatenate([-np.sin(b), -np.sin(b)])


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
        out = np.empty(plan.n)
        if not len(self.edges):
            out[:] = max_range
        else:
            a = heading + plan.centre
            kernels.scan_uniform(
                self._px, self._py, self._nx, self._ny, self._vid, self._n_vertices, float(ox), float(oy),
                math.cos(a), math.sin(a), math.cos(heading), math.sin(heading), plan.inv_step, plan.off_top,
                plan.off_bot, plan.m_x, plan.m_y, float(max_range), len(self._nx) > CULL_ABOVE, out)
        return out[::-1].copy() if plan.reverse else out

    def cast(self, ox: float, oy: float, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Exact dense ray casts from (ox, oy) along world ``angles`` (any spacing)."""
        angles = np.asarray(angles, dtype=float).ravel()
        R = float(max_range)
        if not len(self.edges) or not len(angles):
            return np.full(angles.shape, R)
        ux, uy = np.cos(angles), np.sin(angles)
        return kernels.cast(self._px[0], self._py[0], self._ex, self._ey, self._nx, self._ny,
                            float(ox), float(oy), ux, uy, R)

    def cast_from(self, origins: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Exact dense ray casts, one origin (complex x + iy) per world angle."""
        o = np.asarray(origins, dtype=complex).ravel()
        ox, oy = np.ascontiguousarray(o.real), np.ascontiguousarray(o.imag)
        angles = np.asarray(angles, dtype=float).ravel()
        R = float(max_range)
        if not len(self.edges) or not len(angles):
            return np.full(angles.shape, R)
        ux, uy = np.cos(angles), np.sin(angles)
        return kernels.cast_from(self._px[0], self._py[0], self._ex, self._ey, ox, oy, ux, uy, R)

    def clear(self, ox: float, oy: float, tx: float, ty: float) -> bool:
        """Whether the straight line from (ox, oy) to (tx, ty) crosses no edge (touching
        an edge's end or ending on an edge does not count as crossing)."""
        if not len(self.edges):
            return True
        return kernels.clear(self._px, self._py, self._ex, self._ey, float(ox), float(oy), tx - ox, ty - oy)
