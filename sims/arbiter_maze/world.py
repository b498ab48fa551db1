"""The maze world model and its YAML format (documented in ``docs/worlds.md``).

A :class:`MazeWorld` is immutable static geometry: two-sided walls, solid obstacle
polygons, doors (a crossing line with a cyan marker square in it), optional bitmap
geometry (from a Stage floorplan), the robot's start pose. A simulation
(:class:`~arbiter_maze.sim.MazeSim`) adds the moving parts.

Every validation error names the file, the line and the path of the offending entry,
e.g. ``M1.yaml:40: doors[2].marker: missing required key 'size'``.
"""
from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from arbiter_core.errors import ArbiterInputError, did_you_mean
from arbiter_core.protocols import Door, WorldMap
from arbiter_core.validation import check_flag, check_number

from .geometry import (DEG, bounds_of, ccw, point_in_polygon, point_segment_distance, polygon_edges,
                       polyline_segments, rectangle, segments_cross, signed_area, two_sided)

YamlPath = tuple  # a path into the document: ("doors", 2, "marker")
#: The largest side of a world (m): the simulator's collision grid has a cell per half metre.
MAX_SIDE = 1000.0


def format_path(path: YamlPath) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


@dataclass(frozen=True, eq=False)
class DoorSpec:
    """A doorway: its crossing line (2 x 2) and its marker square."""

    line: np.ndarray
    marker: np.ndarray                 # K x 2 polygon (counter-clockwise)
    marker_center: tuple[float, float]
    marker_height: float
    label: str = ""

    @property
    def width(self) -> float:
        return float(np.hypot(*(self.line[1] - self.line[0])))


@dataclass(frozen=True, eq=False)
class MazeWorld:
    """Static geometry of a world (see the module docstring)."""

    name: str
    bounds: tuple[float, float, float, float]
    walls: np.ndarray                                   # S x 2 x 2, two-sided
    start: tuple[float, float, float]
    obstacles: tuple[np.ndarray, ...] = ()              # counter-clockwise polygons
    doors: tuple[DoorSpec, ...] = ()
    bitmaps: tuple[Any, ...] = ()                       # arbiter_maze.bitmap.BitmapGeometry
    source: str = "<memory>"
    description: str = ""
    dt: float | None = None                             # the file's own step, if it gives one
    wall_labels: tuple[str, ...] = ()
    obstacle_labels: tuple[str, ...] = ()
    lines: Mapping[str, int] = field(default_factory=dict)   # YAML path -> line, for messages
    notes: tuple[str, ...] = ()                         # warnings met while loading

    def __post_init__(self) -> None:
        self.check_extent()

    def check_extent(self) -> None:
        """Refuse a world larger than :data:`MAX_SIDE` a side (the collision grid grows with its
        area), naming the entry that reaches furthest out."""
        parts: list[tuple[str, np.ndarray]] = []
        labels = list(self.wall_labels) or [f"walls[{i}]" for i in range(len(self.walls))]
        parts += [(labels[i] if i < len(labels) else f"walls[{i}]", np.asarray(w, float).reshape(-1, 2))
                  for i, w in enumerate(self.walls)]
        parts += [(self._obstacle_label(i), np.asarray(p, float).reshape(-1, 2)) for i, p in enumerate(self.obstacles)]
        parts += [(d.label or f"doors[{i}]", d.line) for i, d in enumerate(self.doors)]
        parts += [(bm.label, np.asarray(bm.edges, float).reshape(-1, 2)) for bm in self.bitmaps]
        parts += [("start", np.asarray(self.start[:2], float).reshape(1, 2)),
                  ("bounds", np.asarray(self.bounds, float).reshape(2, 2))]     # named last: the entries set them
        pts = np.concatenate([p for _, p in parts if len(p)])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        if np.all(np.isfinite(pts)) and float(np.max(hi - lo)) <= MAX_SIDE:
            return
        centre = np.median(pts, axis=0)
        label, far = max(((lab, p) for lab, p in parts if len(p)),
                         key=lambda e: float(np.nan_to_num(np.abs(e[1] - centre), nan=np.inf).max()))
        point = far[int(np.argmax(np.nan_to_num(np.abs(far - centre), nan=np.inf).max(axis=1)))]
        raise ArbiterInputError(
            f"{self.where(label)}: ({point[0]:.6g}, {point[1]:.6g}) makes the world {hi[0] - lo[0]:.6g} m x "
            f"{hi[1] - lo[1]:.6g} m; the maze simulator takes worlds of at most {MAX_SIDE:g} m a side")

    def where(self, path: str) -> str:
        """``file:line: path`` (or ``file: path``) for messages about entry ``path``."""
        line = self.lines.get(path)
        loc = f"{self.source}:{line}" if line else self.source
        return f"{loc}: {path}" if path else loc

    # -- geometry ---------------------------------------------------------------------
    def solid_edges(self) -> tuple[np.ndarray, list[str]]:
        """Every solid one-sided edge (walls both ways first, then obstacle and bitmap
        outlines) and a label per edge naming where it came from."""
        return self._solid

    @functools.cached_property
    def _solid(self) -> tuple[np.ndarray, list[str]]:
        parts, labels = [], []
        if len(self.walls):
            parts.append(two_sided(self.walls))
            wl = list(self.wall_labels) or [f"walls[{i}]" for i in range(len(self.walls))]
            labels += wl + wl
        for i, poly in enumerate(self.obstacles):
            parts.append(polygon_edges(poly))
            labels += [self._obstacle_label(i)] * len(poly)
        for bm in self.bitmaps:
            parts.append(bm.edges)
            labels += [bm.label] * len(bm.edges)
        edges = np.concatenate(parts) if parts else np.zeros((0, 2, 2))
        return edges, labels

    def _obstacle_label(self, i: int) -> str:
        return self.obstacle_labels[i] if i < len(self.obstacle_labels) else f"obstacles[{i}]"

    def blocked_by(self, x: float, y: float, radius: float) -> str | None:
        """What a disc of ``radius`` at (x, y) overlaps (a label), or None when it is free."""
        edges, labels = self.solid_edges()
        if len(edges):
            d = point_segment_distance((x, y), edges)
            i = int(np.argmin(d))
            if d[i] < radius:
                return labels[i]
        for i, poly in enumerate(self.obstacles):
            if point_in_polygon((x, y), poly):
                return self._obstacle_label(i)
        for bm in self.bitmaps:
            if bm.contains(x, y):
                return bm.label
        return None

    def check_robot(self, radius: float) -> None:
        """Raise :class:`ArbiterInputError` if the start pose or a doorway does not suit
        a robot of ``radius``."""
        x, y, _ = self.start
        what = self.blocked_by(x, y, radius)
        if what is not None:
            raise ArbiterInputError(
                f"{self.where('start')}: the robot (radius {radius:g} m) at ({x:g}, {y:g}) "
                f"overlaps {what}")
        for door in self.doors:
            if door.width < 2 * radius:
                raise ArbiterInputError(
                    f"{self.where(door.label + '.line')}: the doorway is {door.width:g} m wide, "
                    f"narrower than the robot ({2 * radius:g} m)")

    def world_map(self, robot_radius: float = 0.25) -> WorldMap:
        """The core's drawing view of this world."""
        obstacles = [p.copy() for p in self.obstacles]
        for bm in self.bitmaps:
            obstacles += [r.copy() for r in bm.rects]
        doors = [Door(line=d.line.copy(), marker=d.marker.copy()) for d in self.doors]
        return WorldMap(name=self.name, bounds=self.bounds, walls=self.walls.copy(),
                        obstacles=obstacles, doors=doors, start=self.start,
                        robot_radius=float(robot_radius))


def make_door(line: np.ndarray, size: float, center: tuple[float, float] | None = None,
              height: float | None = None, label: str = "") -> DoorSpec:
    """A door whose marker is a square of side ``size`` aligned with the line, centred at
    ``center`` (default: the line's midpoint)."""
    line = np.asarray(line, dtype=float).reshape(2, 2)
    c = line.mean(axis=0) if center is None else np.asarray(center, dtype=float)
    d = line[1] - line[0]
    angle = math.atan2(d[1], d[0])
    marker = rectangle(c, (size, size), angle)
    return DoorSpec(line=line, marker=marker, marker_center=(float(c[0]), float(c[1])),
                    marker_height=float(size if height is None else height), label=label)


# ---------------------------------------------------------------------------------------
# YAML

class _Doc:
    """A document's values and where each came from."""

    def __init__(self, source: str, lines: dict[str, int]):
        self.source = source
        self.lines = lines

    def where(self, path: YamlPath) -> str:
        """``file:line`` of ``path`` (the file alone where the line is unknown)."""
        line = self.lines.get(format_path(path))
        return f"{self.source}:{line}" if line else self.source

    def error(self, path: YamlPath, message: str) -> ArbiterInputError:
        p = format_path(path)
        return ArbiterInputError(f"{self.where(path)}: {p}: {message}" if path else f"{self.where(path)}: {message}")

    def checked(self, path: YamlPath, check: Callable[..., Any], value: Any, **options: Any) -> Any:
        """``check(name, value, **options)`` of :mod:`arbiter_core.validation`, its error located."""
        try:
            return check(format_path(path), value, **options)
        except ArbiterInputError as exc:
            raise ArbiterInputError(f"{self.where(path)}: {exc}") from None


def _compose(text: str, source: str) -> tuple[Any, dict[str, int]]:
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{source}:{mark.line + 1}" if mark is not None else source
        raise ArbiterInputError(f"{where}: not valid YAML: {getattr(exc, 'problem', exc)}") from None
    lines: dict[str, int] = {}
    loader = yaml.SafeLoader("")

    def walk(n: Any, path: YamlPath) -> Any:
        lines.setdefault(format_path(path), n.start_mark.line + 1)
        if isinstance(n, yaml.MappingNode):
            out = {}
            for k, v in n.value:
                key = loader.construct_object(k, deep=True)
                out[key] = walk(v, path + (str(key),))
            return out
        if isinstance(n, yaml.SequenceNode):
            return [walk(v, path + (i,)) for i, v in enumerate(n.value)]
        return loader.construct_object(n, deep=True)

    return (walk(node, ()) if node is not None else None), lines


TOP_KEYS = {"name", "description", "bounds", "boundary", "start", "walls", "obstacles", "doors", "dt"}
RECT_KEYS = {"center", "size", "angle"}
DOOR_KEYS = {"line", "marker"}
MARKER_KEYS = {"size", "center", "height"}


def _mapping(doc: _Doc, value: Any, path: YamlPath, allowed: set[str], required: tuple[str, ...] = ()) -> dict:
    if not isinstance(value, dict):
        raise doc.error(path, f"expected a mapping, got {_kind(value)}")
    for key in value:
        if key not in allowed:
            raise doc.error(path + (str(key),),
                            f"unknown key {key!r}{did_you_mean(str(key), allowed)} "
                            f"expected one of: {', '.join(sorted(allowed))}")
    for key in required:
        if key not in value:
            raise doc.error(path, f"missing required key {key!r}")
    return value


def _kind(value: Any) -> str:
    if isinstance(value, str):
        return repr(value if len(value) <= 40 else value[:37] + "...")
    return {dict: "a mapping", list: "a list", type(None): "nothing"}.get(type(value), f"{value!r}")


def _number(doc: _Doc, value: Any, path: YamlPath, *, positive: bool = False) -> float:
    """A finite number, > 0 if ``positive``."""
    return doc.checked(path, check_number, value, low=0.0 if positive else None, strict_low=positive)


def _numbers(doc: _Doc, value: Any, path: YamlPath, n: int, what: str) -> list[float]:
    if not isinstance(value, list) or len(value) != n:
        raise doc.error(path, f"expected {what}, got {_kind(value)}")
    return [_number(doc, v, path + (i,)) for i, v in enumerate(value)]


def _point(doc: _Doc, value: Any, path: YamlPath) -> np.ndarray:
    return np.array(_numbers(doc, value, path, 2, "a point [x, y]"))


def _points(doc: _Doc, value: Any, path: YamlPath, at_least: int, what: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) < at_least:
        raise doc.error(path, f"expected {what} (a list of at least {at_least} points [x, y]), got {_kind(value)}")
    return np.array([_point(doc, v, path + (i,)) for i, v in enumerate(value)])


def _simple_polygon(doc: _Doc, pts: np.ndarray, path: YamlPath) -> np.ndarray:
    if abs(signed_area(pts)) <= 1e-12:
        raise doc.error(path, "the polygon has zero area")
    k = len(pts)
    edges = polygon_edges(pts)
    for i in range(k):
        for j in range(i + 2, k):
            if i == 0 and j == k - 1:
                continue  # neighbours through the closing edge
            a, b = edges[i]
            c, d = edges[j]
            if segments_cross(tuple(a), tuple(b), tuple(c), tuple(d)):
                raise doc.error(path, f"the polygon crosses itself (edges {i} and {j})")
    return ccw(pts)


def world_from_dict(data: Any, *, source: str = "<dict>", lines: dict[str, int] | None = None,
                    default_name: str = "world") -> MazeWorld:
    """Validate a world given as plain data (the YAML format) and build it."""
    doc = _Doc(source, lines or {})
    top = _mapping(doc, data, (), TOP_KEYS, ("start",))
    name = top.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise doc.error(("name",), f"expected a non-empty string, got {_kind(name)}")
    description = top.get("description", "")
    if not isinstance(description, str):
        raise doc.error(("description",), f"expected a string, got {_kind(description)}")
    sx, sy, sh = _numbers(doc, top["start"], ("start",), 3, "[x, y, heading in degrees]")

    walls, wall_labels = _walls_of(doc, top)
    obstacles, obstacle_labels = _obstacles_of(doc, top)
    doors = _doors_of(doc, top)

    wall_arr = np.concatenate(walls) if walls else np.zeros((0, 2, 2))
    if "bounds" in top:
        b = _numbers(doc, top["bounds"], ("bounds",), 4, "[xmin, ymin, xmax, ymax]")
        if not (b[0] < b[2] and b[1] < b[3]):
            raise doc.error(("bounds",), "expected xmin < xmax and ymin < ymax")
        bounds = tuple(b)
    else:
        bounds = bounds_of([wall_arr.reshape(-1, 2), *obstacles, *(dd.line for dd in doors),
                            np.array([[sx, sy]])])
    boundary = doc.checked(("boundary",), check_flag, top.get("boundary", False))
    if boundary:
        x0, y0, x1, y1 = bounds
        box = polyline_segments(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]))
        wall_arr = np.concatenate([wall_arr, box])
        wall_labels += ["boundary"] * 4
    dt = None
    if "dt" in top:
        dt = _number(doc, top["dt"], ("dt",), positive=True)
    x0, y0, x1, y1 = bounds
    if not (x0 <= sx <= x1 and y0 <= sy <= y1):
        raise doc.error(("start",), f"the start ({sx:g}, {sy:g}) lies outside the bounds {list(bounds)}")
    return MazeWorld(name=name, bounds=tuple(float(v) for v in bounds), walls=wall_arr,
                     start=(sx, sy, sh * DEG), obstacles=tuple(obstacles), doors=tuple(doors),
                     source=source, description=description, dt=dt, wall_labels=tuple(wall_labels),
                     obstacle_labels=tuple(obstacle_labels), lines=dict(doc.lines))


def _walls_of(doc: _Doc, top: dict) -> Any:
    """The ``walls`` polylines as segments, with a label per segment."""
    walls, wall_labels = [], []
    raw_walls = top.get("walls", []) or []
    if not isinstance(raw_walls, list):
        raise doc.error(("walls",), f"expected a list of polylines, got {_kind(raw_walls)}")
    for i, w in enumerate(raw_walls):
        pts = _points(doc, w, ("walls", i), 2, "a polyline")
        segs = polyline_segments(pts)
        for k, seg in enumerate(segs):
            if np.allclose(seg[0], seg[1], rtol=0, atol=1e-12):
                raise doc.error(("walls", i, k + 1), f"zero-length wall segment at ({seg[0][0]:g}, {seg[0][1]:g})")
        walls.append(segs)
        wall_labels += [f"walls[{i}]"] * len(segs)
    return walls, wall_labels


def _obstacles_of(doc: _Doc, top: dict) -> Any:
    """The ``obstacles``: rectangles or polygons, with their labels."""
    obstacles, obstacle_labels = [], []
    raw_obs = top.get("obstacles", []) or []
    if not isinstance(raw_obs, list):
        raise doc.error(("obstacles",), f"expected a list, got {_kind(raw_obs)}")
    for i, o in enumerate(raw_obs):
        path = ("obstacles", i)
        if isinstance(o, dict) and "polygon" in o:
            _mapping(doc, o, path, {"polygon"})
            pts = _points(doc, o["polygon"], path + ("polygon",), 3, "a polygon")
            poly = _simple_polygon(doc, pts, path + ("polygon",))
        elif isinstance(o, dict):
            _mapping(doc, o, path, RECT_KEYS, ("center", "size"))
            c = _point(doc, o["center"], path + ("center",))
            size = _numbers(doc, o["size"], path + ("size",), 2, "a size [width, height]")
            for k, v in enumerate(size):
                if v <= 0:
                    raise doc.error(path + ("size", k), f"expected a positive number, got {v:g}")
            angle = _number(doc, o.get("angle", 0.0), path + ("angle",))
            poly = rectangle(c, size, angle * DEG)
        else:
            raise doc.error(path, "expected a rectangle {center, size, angle} or {polygon: [points]}, "
                                  f"got {_kind(o)}")
        obstacles.append(poly)
        obstacle_labels.append(format_path(path))
    return obstacles, obstacle_labels


def _doors_of(doc: _Doc, top: dict) -> Any:
    """The ``doors``: crossing lines with their marker squares."""
    doors = []
    raw_doors = top.get("doors", []) or []
    if not isinstance(raw_doors, list):
        raise doc.error(("doors",), f"expected a list, got {_kind(raw_doors)}")
    for i, d in enumerate(raw_doors):
        path = ("doors", i)
        _mapping(doc, d, path, DOOR_KEYS, ("line", "marker"))
        line = _points(doc, d["line"], path + ("line",), 2, "a line [[x1, y1], [x2, y2]]")
        if len(line) != 2:
            raise doc.error(path + ("line",), f"expected two points, got {len(line)}")
        width = float(np.hypot(*(line[1] - line[0])))
        if width <= 1e-12:
            raise doc.error(path + ("line",), "the door line has zero length")
        m = _mapping(doc, d["marker"], path + ("marker",), MARKER_KEYS, ("size",))
        size = _number(doc, m["size"], path + ("marker", "size"), positive=True)
        height = _number(doc, m.get("height", size), path + ("marker", "height"), positive=True)
        center = None
        if "center" in m:
            center = _point(doc, m["center"], path + ("marker", "center"))
            off = float(point_segment_distance(center, line[None])[0])
            if off > 0.5 * size + 1e-9:
                raise doc.error(path + ("marker", "center"),
                                f"the marker at ({center[0]:g}, {center[1]:g}) is not in the doorway: "
                                f"{off:.3g} m from the door line (at most half its size, {0.5 * size:g} m)")
        doors.append(make_door(line, size, None if center is None else tuple(center), height,
                               label=format_path(path)))
    return doors


def load_yaml_world(path: str | os.PathLike) -> MazeWorld:
    """Read and validate a YAML world file (cached per file and modification time)."""
    p = Path(path)
    try:
        stat = p.stat()
    except OSError:
        raise ArbiterInputError(f"{p}: world file not found") from None
    return _load_yaml_cached(str(p.resolve()), p.name, stat.st_mtime_ns)


@functools.lru_cache(maxsize=32)
def _load_yaml_cached(resolved: str, shown: str, mtime: int) -> MazeWorld:
    try:
        text = Path(resolved).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ArbiterInputError(f"{shown}: cannot read the world file: {exc}") from None
    data, lines = _compose(text, shown)
    if data is None:
        raise ArbiterInputError(f"{shown}: the world file is empty")
    return world_from_dict(data, source=shown, lines=lines, default_name=Path(resolved).stem)
