"""Whether a robot can do a world's task: a check over any :class:`~arbiter_core.protocols.WorldMap`.

:func:`world_problem` answers, for a disc robot of a given radius, with the first of:

* the start pose is not free (the disc there overlaps a wall or an obstacle);
* a door lies in a wall, or no point of its line has room for the disc;
* a door cannot be reached in order: from the start (door 0), or from where the robot is
  once it has crossed the door before (doors ``1..n-1``), with every door it has crossed
  closed behind it, as the simulation protocol closes them, and without crossing a later
  door's line on the way (that would close the later door first);
* the robot can cross a door's line but not leave it by its radius on the far side,
  which the protocol needs before the door counts as crossed.

The search is over a grid of cells of side ``h`` (default the radius / 8). A cell is free
when the disc centred on it is clear of walls and obstacles within ``h / sqrt(2)``, so a
way the disc can go is never missed (every cell a free path passes through is free) and a
gap narrower than the disc by more than about ``1.2 h`` is never taken for one; a door's
own line is checked exactly. The answer is one line naming the door and where it is
blocked, or None. Walls, obstacles, doors and the start come from the world map alone,
so the check works for any world a simulator gives the registry.
"""
from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.protocols import WorldMap
from arbiter_core.validation import check_number

#: Default cell side as a share of the robot's radius.
CELLS_PER_RADIUS = 8
#: The most cells a search uses; a larger world gets coarser cells.
MAX_CELLS = 3_000_000


def num(v: float) -> str:
    """A coordinate or length for a message: at most 2 decimals, no trailing zeros."""
    return f"{round(float(v), 2) + 0.0:g}"


def point(p: Sequence[float]) -> str:
    return f"({num(p[0])}, {num(p[1])})"


def ordinal(n: int) -> str:
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def segment_distance(px: np.ndarray, py: np.ndarray, a: Sequence[float], b: Sequence[float]) -> np.ndarray:
    """Distance from the points (px, py) (any shape) to the segment a-b."""
    ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    t = np.zeros(np.broadcast(px, py).shape) if den == 0.0 else \
        np.clip(((px - ax) * dx + (py - ay) * dy) / den, 0.0, 1.0)
    return np.hypot(px - (ax + t * dx), py - (ay + t * dy))


def inside_polygon(px: np.ndarray, py: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd test of the points (px, py) against the polygon ``poly`` (K x 2)."""
    inside = np.zeros(np.broadcast(px, py).shape, dtype=bool)
    k = len(poly)
    for i in range(k):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % k]
        if y1 == y2:
            continue
        straddles = (py >= min(y1, y2)) & (py < max(y1, y2))
        xcross = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
        inside ^= straddles & (px < xcross)
    return inside


@dataclass
class Geometry:
    """The solid parts of a world map: segments (walls and obstacle outlines) and polygons."""

    segments: np.ndarray            # M x 2 x 2
    labels: list[str]               # what each segment is, for messages
    polygons: list[np.ndarray]

    @classmethod
    def of(cls, wm: WorldMap) -> "Geometry":
        segs, labels = [], []
        for a, b in np.asarray(wm.walls, float).reshape(-1, 2, 2):
            segs.append((a, b))
            labels.append(f"the wall from {point(a)} to {point(b)}")
        polys = [np.asarray(p, float).reshape(-1, 2) for p in wm.obstacles]
        for poly in polys:
            centre = point(poly.mean(axis=0))
            for i in range(len(poly)):
                segs.append((poly[i], poly[(i + 1) % len(poly)]))
                labels.append(f"the obstacle at {centre}")
        arr = np.array(segs, float).reshape(-1, 2, 2)
        return cls(arr, labels, polys)

    def clearance(self, x: float, y: float, extra: Sequence[np.ndarray] = ()) -> tuple[float, str]:
        """The exact distance from (x, y) to the nearest solid thing (0 inside an obstacle) and its label;
        ``extra`` segments (closed doors) count as walls."""
        best, what = math.inf, "nothing"
        for poly, label in zip(self.polygons, self._polygon_labels()):
            if inside_polygon(np.array(x), np.array(y), poly):
                return 0.0, label
        if len(self.segments):
            d = segment_distance_many(x, y, self.segments)
            i = int(np.argmin(d))
            best, what = float(d[i]), self.labels[i]
        for seg in extra:
            d = float(segment_distance(np.array(x), np.array(y), seg[0], seg[1]))
            if d < best:
                best, what = d, f"the closed door from {point(seg[0])} to {point(seg[1])}"
        return best, what

    def _polygon_labels(self) -> list[str]:
        return [f"the obstacle at {point(p.mean(axis=0))}" for p in self.polygons]


def segment_distance_many(x: float, y: float, segs: np.ndarray) -> np.ndarray:
    """Distance from one point to each of the segments ``segs`` (M x 2 x 2)."""
    a, b = segs[:, 0], segs[:, 1]
    d = b - a
    den = np.einsum("ij,ij->i", d, d)
    t = np.where(den > 0, ((x - a[:, 0]) * d[:, 0] + (y - a[:, 1]) * d[:, 1]) / np.where(den > 0, den, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.hypot(x - (a[:, 0] + t * d[:, 0]), y - (a[:, 1] + t * d[:, 1]))


class Grid:
    """Cell centres over the world (its bounds and geometry, a margin round them)."""

    def __init__(self, wm: WorldMap, geometry: Geometry, radius: float, h: float | None = None):
        pts = [np.array(wm.bounds, float).reshape(2, 2), geometry.segments.reshape(-1, 2),
               np.array([wm.start[:2]], float)] + [np.asarray(d.line, float) for d in wm.doors]
        pts = np.concatenate([p for p in pts if len(p)])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        h = float(h) if h is not None else radius / CELLS_PER_RADIUS
        margin = 2 * radius + 2 * h
        span = hi - lo + 2 * margin
        if span[0] * span[1] / (h * h) > MAX_CELLS:
            h = math.sqrt(span[0] * span[1] / MAX_CELLS)
            margin = 2 * radius + 2 * h
            span = hi - lo + 2 * margin
        self.h = h
        self.x0, self.y0 = lo - margin
        self.nx, self.ny = (int(math.ceil(s / h)) for s in span)
        self.xs = self.x0 + (np.arange(self.nx) + 0.5) * h
        self.ys = self.y0 + (np.arange(self.ny) + 0.5) * h

    def window(self, lo: Sequence[float], hi: Sequence[float]) -> tuple[slice, slice]:
        """The rows and columns whose centres may lie in the box ``lo``-``hi``."""
        j0 = max(int(math.floor((lo[0] - self.x0) / self.h)) - 1, 0)
        j1 = min(int(math.ceil((hi[0] - self.x0) / self.h)) + 1, self.nx)
        i0 = max(int(math.floor((lo[1] - self.y0) / self.h)) - 1, 0)
        i1 = min(int(math.ceil((hi[1] - self.y0) / self.h)) + 1, self.ny)
        return slice(i0, max(i0, i1)), slice(j0, max(j0, j1))

    def near(self, segs: np.ndarray, rho: float) -> np.ndarray:
        """Cells whose centre is closer than ``rho`` to any of ``segs``."""
        mask = np.zeros((self.ny, self.nx), dtype=bool)
        for a, b in segs:
            rows, cols = self.window(np.minimum(a, b) - rho, np.maximum(a, b) + rho)
            if rows.start == rows.stop or cols.start == cols.stop:
                continue
            d = segment_distance(self.xs[cols][None, :], self.ys[rows][:, None], a, b)
            mask[rows, cols] |= d < rho
        return mask

    def inside(self, polygons: Sequence[np.ndarray]) -> np.ndarray:
        """Cells whose centre lies inside any of ``polygons``."""
        mask = np.zeros((self.ny, self.nx), dtype=bool)
        for poly in polygons:
            rows, cols = self.window(poly.min(axis=0), poly.max(axis=0))
            if rows.start == rows.stop or cols.start == cols.stop:
                continue
            mask[rows, cols] |= inside_polygon(self.xs[cols][None, :], self.ys[rows][:, None], poly)
        return mask

    def cuts(self, line: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The grid's edges (between 4-neighbour centres) that cross ``line``, as the door rule
        of :func:`arbiter_core.doors.crosses_line` counts a crossing: horizontal edges
        (ny x nx-1) and vertical ones (ny-1 x nx)."""
        a, b = np.asarray(line, float)
        hcut = np.zeros((self.ny, max(self.nx - 1, 0)), dtype=bool)
        vcut = np.zeros((max(self.ny - 1, 0), self.nx), dtype=bool)
        rows, cols = self.window(np.minimum(a, b), np.maximum(a, b))
        X, Y = np.meshgrid(self.xs[cols], self.ys[rows])
        c0 = cols.start
        r0 = rows.start
        if X.shape[1] > 1:
            hit = crosses(X[:, :-1], Y[:, :-1], X[:, 1:], Y[:, 1:], a, b)
            hcut[rows, c0:c0 + hit.shape[1]] |= hit
        if X.shape[0] > 1:
            hit = crosses(X[:-1], Y[:-1], X[1:], Y[1:], a, b)
            vcut[r0:r0 + hit.shape[0], cols] |= hit
        return hcut, vcut

    def centre(self, i: int, j: int) -> tuple[float, float]:
        return float(self.xs[j]), float(self.ys[i])

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        j = min(max(int((x - self.x0) / self.h), 0), self.nx - 1)
        i = min(max(int((y - self.y0) / self.h), 0), self.ny - 1)
        return i, j


def crosses(px, py, qx, qy, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:func:`arbiter_core.doors.crosses_line` for arrays of moves p -> q across one segment a-b."""
    sp = (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0]) > 0.0
    sq = (b[0] - a[0]) * (qy - a[1]) - (b[1] - a[1]) * (qx - a[0]) > 0.0
    d1x, d1y = qx - px, qy - py
    d2x, d2y = b[0] - a[0], b[1] - a[1]
    den = d1x * d2y - d1y * d2x
    safe = np.where(den == 0.0, 1.0, den)
    u = ((a[0] - px) * d1y - (a[1] - py) * d1x) / safe
    return (sp != sq) & (den != 0.0) & (u >= 0.0) & (u <= 1.0)


def components(free: np.ndarray, hcut: np.ndarray, vcut: np.ndarray) -> np.ndarray:
    """A component label per cell (-1 where not free), 4-neighbours joined unless their edge is cut.

    Labelled on a grid of twice the resolution in which the edges are cells of their own
    (free when both ends are free and the edge is not cut)."""
    from scipy import ndimage

    ny, nx = free.shape
    big = np.zeros((2 * ny - 1, 2 * nx - 1), dtype=bool)
    big[::2, ::2] = free
    big[::2, 1::2] = free[:, :-1] & free[:, 1:] & ~hcut
    big[1::2, ::2] = free[:-1, :] & free[1:, :] & ~vcut
    labels, _ = ndimage.label(big)
    return labels[::2, ::2].astype(np.int64) - 1



def door_name(k: int, n: int, line: np.ndarray) -> str:
    return f"doors[{k}] (the {ordinal(k + 1)} of {n}, line {point(line[0])}-{point(line[1])})"


def along_wall(line: np.ndarray, geometry: Geometry, tol: float = 1e-9) -> str | None:
    """The wall (or obstacle side) that runs along ``line`` over some length, if any."""
    a, b = line
    length = float(np.hypot(*(b - a)))
    for (p, q), label in zip(geometry.segments, geometry.labels):
        d = q - p
        seg_len = float(np.hypot(*d))
        if seg_len == 0.0:
            continue
        off = [abs(d[0] * (v[1] - p[1]) - d[1] * (v[0] - p[0])) / seg_len for v in (a, b)]
        if max(off) > tol * max(1.0, seg_len):
            continue
        t = sorted(float(np.dot(v - p, d)) / seg_len for v in (a, b))
        if min(t[1], seg_len) - max(t[0], 0.0) > 1e-6 * max(1.0, length):
            return label
    return None


def line_room(line: np.ndarray, geometry: Geometry, closed: Sequence[np.ndarray], radius: float,
              h: float) -> tuple[float, tuple[float, float], str]:
    """The most room (clearance) the disc finds on ``line``, where, and what limits it there."""
    a, b = line
    length = float(np.hypot(*(b - a)))
    n = max(2, int(math.ceil(length / min(h / 4, max(length, 1e-9) / 200))) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = a + t * (b - a)
    segs = np.concatenate([geometry.segments, np.array(closed, float).reshape(-1, 2, 2)])
    labels = geometry.labels + [f"the closed door from {point(c[0])} to {point(c[1])}" for c in closed]
    if len(segs):
        d = np.stack([segment_distance(pts[:, 0], pts[:, 1], p, q) for p, q in segs], axis=1)
        near = np.argmin(d, axis=1)
        room = d[np.arange(n), near]
    else:
        near, room = np.zeros(n, dtype=int), np.full(n, np.inf)
    for poly in geometry.polygons:
        room = np.where(inside_polygon(pts[:, 0], pts[:, 1], poly), 0.0, room)
    i = int(np.argmax(room))
    what = labels[int(near[i])] if len(segs) else "nothing"
    if room[i] <= 0.0:
        inside = [k for k, poly in enumerate(geometry.polygons) if inside_polygon(pts[i, 0], pts[i, 1], poly)]
        what = f"the obstacle at {point(geometry.polygons[inside[0]].mean(axis=0))}" if inside else what
    return float(room[i]), (float(pts[i, 0]), float(pts[i, 1])), what



def start_problem(wm: WorldMap, geometry: Geometry, radius: float) -> str | None:
    x, y = float(wm.start[0]), float(wm.start[1])
    c, what = geometry.clearance(x, y)
    if c < radius - 1e-9:
        return f"start: the robot (radius {radius:g} m) at {point((x, y))} overlaps {what}"
    return None


def door_line_problem(k: int, wm: WorldMap, geometry: Geometry, radius: float, h: float) -> str | None:
    """Whether door ``k`` lies in a wall, or its line has no point with room for the disc
    (the doors before it closed)."""
    lines = [np.asarray(d.line, float) for d in wm.doors]
    name = door_name(k, len(lines), lines[k])
    room, where, what = line_room(lines[k], geometry, lines[:k], radius, h)
    if room >= radius - h / 8:
        return None
    wall = along_wall(lines[k], geometry)
    if wall is not None:
        return f"{name} lies in a wall: {wall} runs along it; a door must stand in a gap between walls"
    if room <= 1e-9:
        return f"{name} lies in {what}: no point of its line is clear of it"
    return (f"{name} is too narrow for the robot (radius {radius:g} m): no point of its line has "
            f"{radius:g} m of room (at most {num(room)} m, at {point(where)}, limited by {what})")


def crossing_ends(grid: Grid, free: np.ndarray, reach: np.ndarray, hcut: np.ndarray,
                  vcut: np.ndarray) -> np.ndarray:
    """Cells the robot gets to by crossing a cut edge from ``reach`` (a mask)."""
    out = np.zeros_like(free)
    h_edge = hcut & free[:, :-1] & free[:, 1:]
    v_edge = vcut & free[:-1, :] & free[1:, :]
    out[:, 1:] |= h_edge & reach[:, :-1]
    out[:, :-1] |= h_edge & reach[:, 1:]
    out[1:, :] |= v_edge & reach[:-1, :]
    out[:-1, :] |= v_edge & reach[1:, :]
    return out


def nearest_to(grid: Grid, mask: np.ndarray, line: np.ndarray) -> tuple[float, tuple[float, float]]:
    """The cell of ``mask`` nearest to ``line``: its distance and centre."""
    ii, jj = np.nonzero(mask)
    d = segment_distance(grid.xs[jj], grid.ys[ii], line[0], line[1])
    m = int(np.argmin(d))
    return float(d[m]), grid.centre(int(ii[m]), int(jj[m]))


def reach_problem(wm: WorldMap, geometry: Geometry, grid: Grid, radius: float) -> str | None:
    """Follow the doors in order on the grid (module docstring); the first one that fails, or None."""
    lines = [np.asarray(d.line, float) for d in wm.doors]
    n = len(lines)
    rho = radius - grid.h / math.sqrt(2)
    free_static = ~(grid.near(geometry.segments, rho) | grid.inside(geometry.polygons))
    cuts = [grid.cuts(line) for line in lines]
    region = np.zeros_like(free_static)
    region[grid.cell_of(float(wm.start[0]), float(wm.start[1]))] = True
    closed = np.zeros_like(free_static)
    for k in range(n):
        free = free_static & ~closed
        hcut = np.logical_or.reduce([c[0] for c in cuts[k:]])
        vcut = np.logical_or.reduce([c[1] for c in cuts[k:]])
        labels = components(free, hcut, vcut)
        reach = member(labels, labels[region])
        ends = crossing_ends(grid, free, reach, *cuts[k])
        name = door_name(k, n, lines[k])
        if not ends.any():
            return unreachable(k, name, grid, free, reach, cuts, lines, radius)
        band = grid.near(lines[k][None], rho)
        landed = member(labels, labels[ends]) & ~band
        if not landed.any():
            _, where = nearest_to(grid, ends, lines[k])
            return (f"{name}: the robot (radius {radius:g} m) can reach its line but not get clear of it "
                    f"by its radius on the far side (crossing near {point(where)}), so the door never counts "
                    f"as crossed")
        region, closed = landed, closed | band
    return None


def member(labels: np.ndarray, chosen: np.ndarray) -> np.ndarray:
    """Cells whose component label is among ``chosen`` (labels -1, not free, never)."""
    keep = np.unique(chosen[chosen >= 0])
    return np.isin(labels, keep) if keep.size else np.zeros(labels.shape, dtype=bool)


def unreachable(k: int, name: str, grid: Grid, free: np.ndarray, reach: np.ndarray,
                cuts: list[tuple[np.ndarray, np.ndarray]], lines: list[np.ndarray], radius: float) -> str:
    """The line saying why door ``k`` cannot be crossed from ``reach``: only through a later door,
    or closed off (where the robot gets nearest)."""
    if k + 1 < len(lines):
        labels = components(free, *cuts[k])
        wider = member(labels, labels[reach])
        if crossing_ends(grid, free, wider, *cuts[k]).any():
            later = next((j for j in range(k + 1, len(lines))
                          if crossing_ends(grid, free, reach, *cuts[j]).any()), k + 1)
            return (f"{name} is reached only through doors[{later}]'s line, which would close doors[{later}] "
                    f"first; the doors are crossed in the order listed")
    origin = "the start" if k == 0 else f"doors[{k - 1}]"
    if not reach.any():
        reach = free
    d, where = nearest_to(grid, reach, lines[k])
    return (f"{name} cannot be reached from {origin} by the robot (radius {radius:g} m): walls or "
            f"obstacles close it off; the robot's centre gets no nearer than {num(d)} m to the line, "
            f"at {point(where)}")


def world_problem(wm: WorldMap, radius: float, *, h: float | None = None) -> str | None:
    """The first reason a disc robot of ``radius`` cannot do ``wm``'s task (module docstring),
    as one line, or None. ``h`` is the search's cell side (default radius / 8)."""
    check_number("robot radius", radius, low=0.0, strict_low=True)
    geometry = Geometry.of(wm)
    problem = start_problem(wm, geometry, float(radius))
    if problem is not None:
        return problem
    grid = Grid(wm, geometry, float(radius), h)
    for k in range(len(wm.doors)):
        problem = door_line_problem(k, wm, geometry, float(radius), grid.h)
        if problem is not None:
            return problem
    return reach_problem(wm, geometry, grid, float(radius)) if wm.doors else None


_CACHE: dict[str, str | None] = {}


def fingerprint(wm: WorldMap, radius: float) -> str:
    """A digest of everything the check reads: bounds, walls, obstacles, doors, start, radius."""
    sha = hashlib.sha256(repr((tuple(map(float, wm.bounds)), tuple(map(float, wm.start[:2])),
                               float(radius))).encode())
    for arr in (wm.walls, *wm.obstacles, *(d.line for d in wm.doors)):
        a = np.ascontiguousarray(arr, dtype=float)
        sha.update(repr(a.shape).encode())
        sha.update(a.tobytes())
    return sha.hexdigest()


def check_world(wm: WorldMap, radius: float, *, where: str = "") -> None:
    """Raise :class:`ArbiterInputError` (``where`` leading its line) when :func:`world_problem`
    finds one; the answer is kept per world geometry and radius for the process."""
    key = fingerprint(wm, radius)
    if key not in _CACHE:
        if len(_CACHE) >= 64:
            _CACHE.clear()
        _CACHE[key] = world_problem(wm, radius)
    problem = _CACHE[key]
    if problem is not None:
        raise ArbiterInputError(f"{where}{problem}")
