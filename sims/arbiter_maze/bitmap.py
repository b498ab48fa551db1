"""Occupancy bitmaps turned into geometry, once, at load time.

A bitmap of ``H x W`` pixels (row 0 at the top) is stretched over a ``size`` rectangle
centred on a pose, non-uniformly if the aspect ratios differ, and flipped so that image
rows run down while world y runs up. Two views of it are built:

* its *outline*: the boundary between occupied and free pixels as one-sided edges
  (solid on the left), consecutive pixel sides merged into one edge; this is what the
  simulation casts rays against and collides with;
* *merged rectangles*: runs of occupied pixels per row, merged with identical runs in
  the rows below; these are what a picture fills in.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class BitmapGeometry:
    label: str                              # where it came from, for messages
    occupied: np.ndarray                    # H x W bool, row 0 at the top
    size: tuple[float, float]
    pose: tuple[float, float, float]        # centre x, y and rotation (rad)
    rects: tuple[np.ndarray, ...]           # merged rectangles, 4 x 2 world polygons
    edges: np.ndarray                       # outline, E x 2 x 2 world edges, solid on the left

    def contains(self, x: float, y: float) -> bool:
        """Whether (x, y) lies in an occupied pixel."""
        cx, cy, a = self.pose
        c, s = math.cos(a), math.sin(a)
        dx, dy = x - cx, y - cy
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        h, w = self.occupied.shape
        j = math.floor((lx / self.size[0] + 0.5) * w)
        i = math.floor((0.5 - ly / self.size[1]) * h)
        return 0 <= i < h and 0 <= j < w and bool(self.occupied[i, j])


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Runs of True along axis 1: (row, start, end) with end exclusive."""
    rows, cols = mask.shape
    padded = np.zeros((rows, cols + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    d = np.diff(padded, axis=1)
    r0, c0 = np.nonzero(d == 1)
    r1, c1 = np.nonzero(d == -1)
    return r0, c0, c1


def outline_edges(occ: np.ndarray) -> np.ndarray:
    """The occupied region's boundary in pixel-grid coordinates (u = column, v = row,
    v growing downwards), as ``E x 2 x 2`` edges with the occupied side on the left *in
    the y-up world* (i.e. after v is flipped)."""
    h, w = occ.shape
    occ = occ.astype(bool)
    vert = np.zeros((h + 2, w), dtype=bool)
    vert[1:-1] = occ
    above, below = vert[:-1], vert[1:]                # horizontal grid line v = 0..h
    out = []
    # occupied above (world +y) -> edge runs in +u (world +x); occupied below -> -u
    for mask, forward in ((above & ~below, True), (below & ~above, False)):
        v, u0, u1 = _runs(mask)
        a = np.stack([u0, v], axis=1)
        b = np.stack([u1, v], axis=1)
        out.append(np.stack([a, b] if forward else [b, a], axis=1))
    horiz = np.zeros((h, w + 2), dtype=bool)
    horiz[:, 1:-1] = occ
    left, right = horiz[:, :-1], horiz[:, 1:]          # vertical grid line u = 0..w
    # occupied left (world -x) -> edge runs in world +y, i.e. -v; occupied right -> +v
    for mask, up in ((left & ~right, True), (right & ~left, False)):
        u, v0, v1 = _runs(mask.T)
        a = np.stack([u, v0], axis=1)
        b = np.stack([u, v1], axis=1)
        out.append(np.stack([b, a] if up else [a, b], axis=1))
    return np.concatenate(out).astype(float) if out else np.zeros((0, 2, 2))


def merged_rectangles(occ: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Occupied pixels as rectangles (u0, v0, u1, v1), ends exclusive: each row's runs,
    merged downwards with identical runs of the next rows."""
    r, c0, c1 = _runs(occ.astype(bool))
    open_: dict[tuple[int, int], int] = {}
    rects = []
    by_row: dict[int, list[tuple[int, int]]] = {}
    for row, a, b in zip(r.tolist(), c0.tolist(), c1.tolist()):
        by_row.setdefault(row, []).append((a, b))
    for row in range(occ.shape[0] + 1):
        runs = set(by_row.get(row, ()))
        for key in [k for k in open_ if k not in runs]:
            rects.append((key[0], open_.pop(key), key[1], row))
        for key in runs:
            open_.setdefault(key, row)
    return rects


def bitmap_geometry(occupied: np.ndarray, size: tuple[float, float], pose: tuple[float, float, float],
                    label: str) -> BitmapGeometry:
    """Geometry of ``occupied`` (H x W bool, row 0 at the top) stretched over ``size``
    (m) centred at ``pose`` (x, y, rotation in rad)."""
    occ = np.ascontiguousarray(occupied, dtype=bool)
    h, w = occ.shape
    sx, sy = float(size[0]), float(size[1])
    cx, cy, a = (float(v) for v in pose)
    c, s = math.cos(a), math.sin(a)

    def world(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        lx = -0.5 * sx + u * (sx / w)
        ly = 0.5 * sy - v * (sy / h)
        return np.stack([cx + c * lx - s * ly, cy + s * lx + c * ly], axis=-1)

    grid_edges = outline_edges(occ)
    edges = world(grid_edges[..., 0], grid_edges[..., 1]) if len(grid_edges) else np.zeros((0, 2, 2))
    rects = []
    for u0, v0, u1, v1 in merged_rectangles(occ):
        # counter-clockwise in the world: v grows downwards
        rects.append(world(np.array([u0, u1, u1, u0], float), np.array([v1, v1, v0, v0], float)))
    occ.setflags(write=False)
    return BitmapGeometry(label=label, occupied=occ, size=(sx, sy), pose=(cx, cy, a),
                          rects=tuple(rects), edges=edges)
