"""Plane geometry for the maze: polygons, segments and the disc-versus-segments test.

Conventions: a *segment* array is ``S x 2 x 2`` (segment, end point, x/y). A polygon is
``K x 2`` and is kept counter-clockwise, so its interior lies to the left of each edge
and its outward normal to the right. An *edge* is a one-sided segment: solid on its
left, seen (by rays) and felt (by the robot) from its right. A two-sided wall is the
pair of edges (a, b) and (b, a).
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from arbiter_core.geometry import dist_point_segment

DEG = math.pi / 180.0


def signed_area(poly: np.ndarray) -> float:
    """Shoelace area: positive for a counter-clockwise polygon."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def ccw(poly: np.ndarray) -> np.ndarray:
    """The polygon as a float array in counter-clockwise order."""
    p = np.asarray(poly, dtype=float).reshape(-1, 2)
    return p[::-1].copy() if signed_area(p) < 0 else p.copy()


def rectangle(center: Sequence[float], size: Sequence[float], angle: float = 0.0) -> np.ndarray:
    """A ``4 x 2`` counter-clockwise rectangle: centre, (width, height), rotation (rad)."""
    hw, hh = 0.5 * float(size[0]), 0.5 * float(size[1])
    c, s = math.cos(angle), math.sin(angle)
    local = np.array([[-hw, -hh], [hw, -hh], [hw, hh], [-hw, hh]])
    return local @ np.array([[c, s], [-s, c]]) + np.asarray(center, dtype=float)


def polygon_edges(poly: np.ndarray) -> np.ndarray:
    """The closed polygon's edges in order, ``K x 2 x 2``."""
    return np.stack([poly, np.roll(poly, -1, axis=0)], axis=1)


def two_sided(segments: np.ndarray) -> np.ndarray:
    """Walls as edges: each segment once in each direction, ``2S x 2 x 2``."""
    segments = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
    return np.concatenate([segments, segments[:, ::-1]], axis=0)


def polyline_segments(points: np.ndarray) -> np.ndarray:
    """Consecutive points joined, ``(K-1) x 2 x 2``."""
    return np.stack([points[:-1], points[1:]], axis=1)


def point_segment_distance(p: Sequence[float], segments: np.ndarray) -> np.ndarray:
    """Distance from point ``p`` to each of ``segments`` (vectorised)."""
    a = segments[:, 0]
    e = segments[:, 1] - a
    d = np.asarray(p, dtype=float) - a
    l2 = np.einsum("ij,ij->i", e, e)
    t = np.clip(np.einsum("ij,ij->i", d, e) / np.where(l2 > 0, l2, 1.0), 0.0, 1.0)
    q = d - t[:, None] * e
    return np.hypot(q[:, 0], q[:, 1])


def point_in_polygon(p: Sequence[float], poly: np.ndarray) -> bool:
    """Even-odd rule; points on the boundary may go either way."""
    x, y = float(p[0]), float(p[1])
    xs, ys = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(xs, -1), np.roll(ys, -1)
    crosses = (ys > y) != (yn > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = xs + (y - ys) * (xn - xs) / (yn - ys)
    return bool(np.count_nonzero(crosses & (x < xint)) % 2)


def segments_cross(p: tuple[float, float], q: tuple[float, float],
                   a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Whether segment p-q meets segment a-b (end points included), scalar arithmetic."""
    d1x, d1y = q[0] - p[0], q[1] - p[1]
    d2x, d2y = b[0] - a[0], b[1] - a[1]
    den = d1x * d2y - d1y * d2x
    wx, wy = a[0] - p[0], a[1] - p[1]
    if den == 0.0:
        return False  # parallel: a grazing pass along a line does not cross it
    t = (wx * d2y - wy * d2x) / den
    u = (wx * d1y - wy * d1x) / den
    return 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0


class SegmentGrid:
    """Segments bucketed in a uniform grid, for "does a disc of radius <= reach touch any?".

    Each cell lists every segment that comes within ``reach`` of some point of the cell,
    so a query looks at one cell only and tests its few segments (:meth:`packed` gives
    the arrays that :func:`arbiter_maze.kernels.overlaps` queries).
    """

    def __init__(self, segments: np.ndarray, reach: float, cell: float = 0.5):
        self.reach = float(reach)
        self.cell = float(cell)
        self.inv = 1.0 / self.cell
        self.cells: dict[tuple[int, int], list[tuple[float, float, float, float, float]]] = {}
        self.count = 0
        for seg in np.asarray(segments, dtype=float).reshape(-1, 2, 2):
            self.add(seg)

    def add(self, seg: np.ndarray) -> None:
        (x1, y1), (x2, y2) = ((float(seg[0][0]), float(seg[0][1])), (float(seg[1][0]), float(seg[1][1])))
        ex, ey = x2 - x1, y2 - y1
        l2 = ex * ex + ey * ey
        entry = (x1, y1, ex, ey, 1.0 / l2 if l2 > 0 else 0.0)
        pad = self.reach
        half_diag = 0.5 * self.cell * math.sqrt(2.0)
        i0 = math.floor((min(x1, x2) - pad) * self.inv)
        i1 = math.floor((max(x1, x2) + pad) * self.inv)
        j0 = math.floor((min(y1, y2) - pad) * self.inv)
        j1 = math.floor((max(y1, y2) + pad) * self.inv)
        for i in range(i0, i1 + 1):
            cx = (i + 0.5) * self.cell
            for j in range(j0, j1 + 1):
                cy = (j + 0.5) * self.cell
                if dist_point_segment(cx, cy, x1, y1, x2, y2) <= pad + half_diag:
                    self.cells.setdefault((i, j), []).append(entry)
        self.count += 1

    def packed(self) -> tuple[tuple[float, int, int, int, int], np.ndarray, np.ndarray]:
        """The grid as arrays for a compiled query: ((1 / cell, first i, first j, cells
        along i, cells along j), cell c = i * nj + j's entries at starts[c]:starts[c + 1]
        of ``entries`` (rows x1, y1, ex, ey, 1 / |e|^2), entries)."""
        if not self.cells:
            return (self.inv, 0, 0, 0, 0), np.zeros(1, dtype=np.int64), np.zeros((0, 5))
        i0 = min(i for i, _ in self.cells)
        j0 = min(j for _, j in self.cells)
        ni = max(i for i, _ in self.cells) - i0 + 1
        nj = max(j for _, j in self.cells) - j0 + 1
        counts = np.zeros(ni * nj, dtype=np.int64)
        for (i, j), bucket in self.cells.items():
            counts[(i - i0) * nj + (j - j0)] = len(bucket)
        starts = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        entries = np.zeros((int(starts[-1]), 5))
        for (i, j), bucket in self.cells.items():
            c = (i - i0) * nj + (j - j0)
            entries[starts[c]:starts[c + 1]] = bucket
        return (self.inv, i0, j0, ni, nj), starts, entries


#: Half-length of the tiny cap put across a wall's free end (m).
CAP = 1e-10


def end_caps(walls: np.ndarray, others: np.ndarray) -> np.ndarray:
    """Tiny caps across the free ends of ``walls`` (end points that no other wall or
    edge touches), as one-sided edges facing away from their wall, ``C x 2 x 2``.

    A ray running exactly along a wall's line sees the wall end-on, with zero width; the
    cap, perpendicular to the wall and ``CAP`` long each way, gives that ray the wall's
    end point as its hit (an isolated segment seen end-on would otherwise be invisible).
    """
    walls = np.asarray(walls, dtype=float).reshape(-1, 2, 2)
    if not len(walls):
        return np.zeros((0, 2, 2))
    everything = np.concatenate([walls, np.asarray(others, dtype=float).reshape(-1, 2, 2)])
    caps = []
    for i, (a, b) in enumerate(walls):
        for p, inward in ((a, b - a), (b, a - b)):
            dist = point_segment_distance(p, everything)
            dist[i] = np.inf
            if dist.min() > 1e-9:
                d = inward / np.hypot(*inward)
                perp = np.array([-d[1], d[0]]) * CAP
                caps.append([p + perp, p - perp])         # solid (left) side towards the wall
    return np.array(caps) if caps else np.zeros((0, 2, 2))


def bounds_of(points: Iterable[np.ndarray]) -> tuple[float, float, float, float]:
    """Bounding box of several point arrays (each ... x 2)."""
    pts = [np.asarray(p, dtype=float).reshape(-1, 2) for p in points]
    pts = [p for p in pts if len(p)]
    if not pts:
        return (0.0, 0.0, 1.0, 1.0)
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
