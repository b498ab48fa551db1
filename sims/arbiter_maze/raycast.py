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


class EdgeSet:
    """One-sided edges (``E x 2 x 2``, solid on the left of a->b; zero-length ones dropped) as
    the arrays the kernels take (:attr:`arrays`, see :mod:`arbiter_maze.kernels`): end points,
    free-side normals, edge vectors, each end point's vertex (equal bits, equal vertex: the
    scan's atan2 once per vertex) and, for doors' edges, each edge's door (``owner``; walls -1)."""

    def __init__(self, edges: np.ndarray, owner: np.ndarray | None = None):
        edges = np.asarray(edges, dtype=float).reshape(-1, 2, 2)
        e = edges[:, 1] - edges[:, 0]
        length = np.hypot(e[:, 0], e[:, 1])
        keep = length > 0
        edges, e, length = edges[keep], e[keep], length[keep]
        self.edges = edges
        px = np.ascontiguousarray(edges[:, :, 0].T)            # 2 x E: end a, end b
        py = np.ascontiguousarray(edges[:, :, 1].T)
        nx, ny = e[:, 1] / length, -e[:, 0] / length           # right-hand normal: the free side
        bits = np.ascontiguousarray(np.stack([px, py], axis=-1)).view(np.int64).reshape(-1, 2)
        _, vid = np.unique(bits, axis=0, return_inverse=True)
        vid = np.ascontiguousarray(vid.reshape(2, -1), dtype=np.int64)
        owner = np.full(len(edges), -1, dtype=np.int64) if owner is None else np.asarray(owner, dtype=np.int64)[keep]
        E = len(edges)
        F = np.concatenate([px, py, [nx, ny], [px[1] - px[0], py[1] - py[0]]]).reshape(8, E)
        I = np.concatenate([vid, owner[None, :]]).reshape(3, E)
        self.arrays = (np.ascontiguousarray(F), np.ascontiguousarray(I), int(vid.max()) + 1 if vid.size else 0)

    def __len__(self) -> int:
        return len(self.edges)


#: The index's cell (m); larger in big worlds, so that cells x edges stays under INDEX_BUDGET.
INDEX_CELL = 0.5
INDEX_BUDGET = 1_500_000
#: Widening of a cell's bearing hull of an edge (rad): numpy's arctan2 against the kernels' atan2.
HULL_SLACK = 1e-9


def edge_index(walls: EdgeSet, cell: float = INDEX_CELL) -> tuple:
    """A grid over the walls, for :func:`arbiter_maze.kernels.scan_walls`: per cell, every wall
    in order of its distance from the cell, and per (cell, wall) that distance (a lower bound
    for any origin in the cell), how far the wall's ends can be from such an origin, and the
    hull of the wall's bearings from anywhere in the cell (its start and width, rad; NaN where
    the cell is too near the wall for one). Empty for no walls, or too many to index."""
    empty = (np.zeros(3), np.zeros(2, dtype=np.int64), np.zeros((1, 0), dtype=np.int64), np.zeros((4, 1, 0)))
    E = len(walls)
    pts = walls.edges.reshape(-1, 2)
    if not E:
        return empty
    lo, hi = pts.min(axis=0) - cell, pts.max(axis=0) + cell
    while math.prod(np.ceil((hi - lo) / cell)) * E > INDEX_BUDGET:
        cell *= 2.0
        if cell > 8.0:
            return empty
    ni, nj = (int(v) for v in np.ceil((hi - lo) / cell))
    centres = np.stack(np.meshgrid(lo[0] + (np.arange(ni) + 0.5) * cell, lo[1] + (np.arange(nj) + 0.5) * cell,
                                   indexing="ij"), axis=-1).reshape(-1, 2)
    a, b = walls.edges[:, 0], walls.edges[:, 1]
    d = b - a
    rel = centres[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("cek,ek->ce", rel, d) / np.einsum("ek,ek->e", d, d), 0.0, 1.0)
    half_diag = cell * math.sqrt(0.5)
    near = np.hypot(*np.moveaxis(rel - t[..., None] * d, -1, 0))
    bound = np.maximum(near - half_diag, 0.0)
    reach = half_diag + np.maximum(np.hypot(*np.moveaxis(rel, -1, 0)),
                                   np.hypot(*np.moveaxis(centres[:, None, :] - b[None, :, :], -1, 0)))
    start, width = _hulls(lo, ni, nj, a, b, cell, bound)
    order = np.argsort(near, axis=1, kind="stable").astype(np.int64)
    rows = np.ascontiguousarray(np.stack([np.take_along_axis(v, order, axis=1) for v in (bound, reach, start, width)]))
    return np.array([lo[0], lo[1], 1.0 / cell]), np.array([ni, nj], dtype=np.int64), order, rows


def _hulls(lo: np.ndarray, ni: int, nj: int, a: np.ndarray, b: np.ndarray, cell: float,
           bound: np.ndarray) -> tuple:
    """Per (cell, wall), the bearings of the wall from the cell's corners (the extremes over the
    cell: a bearing to a point moves monotonically along a straight side) as (start, width),
    widened by HULL_SLACK; NaN where the cell comes within a tenth of its size of the wall or
    the hull is wider than 90 degrees. Each grid corner's bearings are computed once."""
    gx, gy = lo[0] + np.arange(ni + 1) * cell, lo[1] + np.arange(nj + 1) * cell
    ends = np.concatenate([a, b])                                        # 2E x 2
    ang = np.arctan2(ends[None, None, :, 1] - gy[None, :, None], ends[None, None, :, 0] - gx[:, None, None])
    corners = np.stack([ang[:-1, :-1], ang[1:, :-1], ang[1:, 1:], ang[:-1, 1:]], axis=-1)  # ni x nj x 2E x 4
    E = len(a)
    corners = corners.reshape(ni * nj, 2, E, 4).transpose(0, 2, 1, 3).reshape(ni * nj, E, 8)
    ref = corners[..., :1]
    dev = (corners - ref + math.pi) % (2 * math.pi) - math.pi             # around one of them
    start = ref[..., 0] + dev.min(axis=-1) - HULL_SLACK
    width = dev.max(axis=-1) - dev.min(axis=-1) + 2 * HULL_SLACK
    bad = (bound < 0.1 * cell) | (width > 0.5 * math.pi)
    return np.where(bad, np.nan, start), np.where(bad, np.nan, width)


class RayCaster:
    """Ray casts against walls (``edges``, ``E x 2 x 2``, solid on the left of a->b) and,
    optionally, doors (``door_lines``, K x 2 x 2, both sides solid) that count only where the
    ``closed`` mask passed to a cast says so."""

    def __init__(self, edges: np.ndarray, door_lines: np.ndarray | None = None):
        self.walls = EdgeSet(edges)
        self.index = edge_index(self.walls)
        lines = np.zeros((0, 2, 2)) if door_lines is None else np.asarray(door_lines, dtype=float).reshape(-1, 2, 2)
        self.doors = EdgeSet(np.concatenate([lines, lines[:, ::-1]]), np.tile(np.arange(len(lines)), 2))
        self.no_doors = np.zeros(len(lines), dtype=np.bool_)
        self.edges = self.walls.edges
        self._plans: dict[bytes, _UniformPlan | None] = {}
        self._last: tuple[np.ndarray | None, _UniformPlan | None] = (None, None)

    def __len__(self) -> int:
        return len(self.walls) + len(self.doors)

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

    def _closed(self, closed: np.ndarray | None) -> np.ndarray:
        return self.no_doors if closed is None else closed

    def scan(self, ox: float, oy: float, heading: float, bearings: np.ndarray, max_range: float,
             closed: np.ndarray | None = None) -> np.ndarray:
        """Distances from (ox, oy) along ``heading + bearings`` to the first edge, at most
        ``max_range`` (the doors ``closed`` says count, none by default)."""
        b = np.asarray(bearings, dtype=float)
        plan = self._plan(b) if b.ndim == 1 else None
        if plan is None:
            return self.cast(ox, oy, b.ravel() + heading, max_range, closed).reshape(b.shape)
        out = np.empty(plan.n)
        a = heading + plan.centre
        kernels.scan_uniform(
            self.walls.arrays, self.index, self.doors.arrays, self._closed(closed), float(ox), float(oy),
            math.cos(a), math.sin(a), math.cos(heading), math.sin(heading), plan.inv_step, plan.off_top,
            plan.off_bot, plan.m_x, plan.m_y, float(max_range), len(self) > CULL_ABOVE, out)
        return out[::-1].copy() if plan.reverse else out

    def cast(self, ox: float, oy: float, angles: np.ndarray, max_range: float,
             closed: np.ndarray | None = None) -> np.ndarray:
        """Exact dense ray casts from (ox, oy) along world ``angles`` (any spacing)."""
        angles = np.asarray(angles, dtype=float).ravel()
        R = float(max_range)
        if not len(self) or not len(angles):
            return np.full(angles.shape, R)
        ux, uy = np.cos(angles), np.sin(angles)
        return kernels.cast(self.walls.arrays, self.doors.arrays, self._closed(closed), float(ox), float(oy),
                            ux, uy, R)

    def cast_from(self, origins: np.ndarray, angles: np.ndarray, max_range: float,
                  closed: np.ndarray | None = None) -> np.ndarray:
        """Exact dense ray casts, one origin (complex x + iy) per world angle."""
        o = np.asarray(origins, dtype=complex).ravel()
        ox, oy = np.ascontiguousarray(o.real), np.ascontiguousarray(o.imag)
        angles = np.asarray(angles, dtype=float).ravel()
        R = float(max_range)
        if not len(self) or not len(angles):
            return np.full(angles.shape, R)
        ux, uy = np.cos(angles), np.sin(angles)
        return kernels.cast_from(self.walls.arrays, self.doors.arrays, self._closed(closed), ox, oy, ux, uy, R)

    def clear(self, ox: float, oy: float, tx: float, ty: float, closed: np.ndarray | None = None) -> bool:
        """Whether the straight line from (ox, oy) to (tx, ty) crosses no edge (touching
        an edge's end or ending on an edge does not count as crossing)."""
        if not len(self):
            return True
        return kernels.clear(self.walls.arrays, self.doors.arrays, self._closed(closed), float(ox), float(oy),
                             tx - ox, ty - oy)
