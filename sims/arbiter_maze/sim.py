"""The simulation: a disc robot with unicycle kinematics in a :class:`MazeWorld`.

Implements :class:`arbiter_core.protocols.Simulation` (and so the range scanner,
marker camera, odometer and collision sensor protocols), and the optional
:class:`~arbiter_core.protocols.DoorStates` (``doors_closed``) and
:class:`~arbiter_core.protocols.Placement` (``place``).

Motion. ``step(v, omega)`` integrates the unicycle exactly over ``dt`` (a circular
arc). If the disc at the new pose would overlap any solid geometry the whole move is
rejected, the pose stays as it was and the step reports a collision: Stage's stall.
Moves longer than the robot's radius are checked at intermediate poses too, so the
robot can never pass through a wall however fast it is commanded.

Doors. When the robot's centre crosses an open door's line the door is *in transit*;
once the disc has left the line on the far side the door counts as crossed and closes
(its line becomes a wall for scans and motion). Backing out through the line cancels
the transit. Crossing every door completes the episode; its time is the task time.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from arbiter_core.doors import crosses_line
from arbiter_core.errors import ArbiterInputError
from arbiter_core.kernels import COMPILED
from arbiter_core.protocols import MarkerSighting, WorldMap

from . import kernels
from .geometry import SegmentGrid, dist_point_segment, end_caps, two_sided
from .raycast import RayCaster
from .world import MazeWorld

TWO_PI = 2.0 * math.pi
#: Stage's default simulation interval (s).
DEFAULT_DT = 0.1


def _wrap(a: float) -> float:
    return (a + math.pi) % TWO_PI - math.pi


def _positive(name: str, value: object) -> float:
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        out = float("nan")
    if not (out > 0 and math.isfinite(out)):
        raise ArbiterInputError(f"{name}: expected a positive number, got {value!r}")
    return out


class _StaticGeometry:
    """What never changes in one world for one robot size: built once, shared by sims."""

    def __init__(self, world: MazeWorld, radius: float):
        edges, _ = world.solid_edges()
        n_walls = len(world.walls)
        caps = end_caps(world.walls, edges[2 * n_walls:])
        self.edges = np.concatenate([edges, caps])
        self.caster = RayCaster(self.edges)
        # the grid needs each wall once: solid_edges lists the walls both ways first
        self.grid = SegmentGrid(edges[len(world.walls):], reach=radius)
        self.packed = self.grid.packed()


_STATIC: dict[tuple[int, float], tuple[MazeWorld, _StaticGeometry]] = {}


def _static(world: MazeWorld, radius: float) -> _StaticGeometry:
    key = (id(world), radius)
    hit = _STATIC.get(key)
    if hit is None or hit[0] is not world:
        if len(_STATIC) > 16:
            _STATIC.clear()
        hit = _STATIC[key] = (world, _StaticGeometry(world, radius))
    return hit[1]


class MazeSim:
    """One robot in a :class:`MazeWorld` (see the module docstring).

    ``actuation_noise`` is the relative standard deviation of Gaussian noise multiplying
    the commanded v and omega at every step (0: none); it is drawn from a generator
    seeded by :meth:`reset`.
    """

    def __init__(self, world: MazeWorld, *, robot_radius: float = 0.25, time_limit: float = 1500.0,
                 dt: float | None = None, actuation_noise: float = 0.0):
        self.world = world
        self.name = world.name
        self.robot_radius = _positive("robot_radius", robot_radius)
        self.time_limit = _positive("time_limit", time_limit)
        self.dt = _positive("dt", dt if dt is not None else (world.dt or DEFAULT_DT))
        noise = float(actuation_noise)
        if not (noise >= 0 and math.isfinite(noise)):
            raise ArbiterInputError(f"actuation_noise: expected a number >= 0, got {actuation_noise!r}")
        self.actuation_noise = noise
        world.check_robot(self.robot_radius)
        self._static = _static(world, self.robot_radius)
        self._doors = [(tuple(map(float, d.line[0])), tuple(map(float, d.line[1]))) for d in world.doors]
        self._door_arr = np.array(self._doors, dtype=float).reshape(-1, 2, 2)
        self._marker_pts = [[(float(x), float(y)) for x, y in d.marker] for d in world.doors]
        self.reset()

    # -- state ------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        """Back to the start: pose, time, odometer, doors all open; reseed the noise."""
        self._x, self._y, self._th = (float(v) for v in self.world.start)
        self._steps = 0
        self._odometer = 0.0
        self._collided = False
        self._closed = np.zeros(len(self._doors), dtype=np.bool_)
        self._transit = np.zeros(len(self._doors), dtype=np.bool_)
        self._closing = np.zeros(len(self._doors), dtype=np.int64)
        self._crossed = 0
        self._completed = False
        self._caster = self._static.caster
        self._closed_segs: list[tuple[tuple[float, float], tuple[float, float]]] = []
        self._closed_arr = np.zeros((0, 2, 2))
        self._rng = np.random.default_rng(seed)

    @property
    def time(self) -> float:
        return self._steps * self.dt

    @property
    def pose(self) -> tuple[float, float, float]:
        return (self._x, self._y, self._th)

    @property
    def odometer(self) -> float:
        return self._odometer

    @property
    def collided(self) -> bool:
        return self._collided

    @property
    def doors_crossed(self) -> int:
        return self._crossed

    @property
    def n_doors(self) -> int:
        return len(self._doors)

    @property
    def doors_closed(self) -> tuple[bool, ...]:
        return tuple(bool(c) for c in self._closed)

    @property
    def completed(self) -> bool:
        return self._completed

    @property
    def done(self) -> bool:
        return self._completed or self._steps * self.dt >= self.time_limit - 1e-9

    def world_map(self) -> WorldMap:
        return self.world.world_map(self.robot_radius)

    def set_pose(self, x: float, y: float, theta: float) -> None:
        """Place the robot (tests, tools); refused where the disc would overlap geometry."""
        if self._overlaps(float(x), float(y)):
            raise ArbiterInputError(f"set_pose: the robot at ({x:g}, {y:g}) would overlap geometry")
        self._x, self._y, self._th = float(x), float(y), _wrap(float(theta))

    def place(self, pose: tuple[float, float, float], doors_closed: "Sequence[bool]") -> None:
        """Put the robot at ``pose`` with exactly the doors ``doors_closed`` closed
        (:class:`arbiter_core.protocols.Placement`), for reading the sensors there; no
        overlap check (a traced pose is one the robot reached), time and odometer kept."""
        closed = [bool(c) for c in doors_closed]
        if len(closed) != len(self._doors):
            raise ArbiterInputError(f"place: doors_closed: expected {len(self._doors)} values, got {len(closed)}")
        x, y, theta = (float(v) for v in pose)
        self._x, self._y, self._th = x, y, _wrap(theta)
        self._closed = closed
        self._transit = [False] * len(self._doors)
        self._crossed = sum(closed)
        self._completed = bool(self._doors) and self._crossed == len(self._doors)
        self._closed_segs = [seg for seg, c in zip(self._doors, closed) if c]
        self._caster = (RayCaster(np.concatenate([self._static.edges, two_sided(np.array(self._closed_segs))]))
                        if self._closed_segs else self._static.caster)

    # -- motion -----------------------------------------------------------------------
    def _overlaps(self, x: float, y: float) -> bool:
        r = self.robot_radius
        if self._static.grid.overlaps(x, y, r):
            return True
        for a, b in self._closed_segs:
            if dist_point_segment(x, y, a, b) < r:
                return True
        return False

    def step(self, v: float, omega: float) -> bool:
        """Advance one ``dt``; True if the move was refused because of contact."""
        if self.done:
            raise RuntimeError("the episode is over (completed or out of time); call reset()")
        v, omega = float(v), float(omega)
        if not (math.isfinite(v) and math.isfinite(omega)):
            raise ArbiterInputError(f"step: expected finite (v, omega), got ({v!r}, {omega!r})")
        if self.actuation_noise:
            nv, nw = self._rng.standard_normal(2)
            v *= 1.0 + self.actuation_noise * float(nv)
            omega *= 1.0 + self.actuation_noise * float(nw)
        if COMPILED:
            return self._step_compiled(v, omega)
        dt = self.dt
        x, y, th = self._x, self._y, self._th
        dist = abs(v) * dt
        r = self.robot_radius
        parts = 1 if dist <= r else int(math.ceil(dist / r))
        path = [(x, y)]
        collided = False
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
            if dist > 0.0 and self._overlaps(nx, ny):
                collided = True
                break
            path.append((nx, ny))
        self._steps += 1
        self._collided = collided
        if not collided:
            self._x, self._y = path[-1]
            self._th = _wrap(th + omega * dt)
            self._odometer += dist
            if dist > 0.0 and self._doors:
                self._update_doors(path)
        return collided

    def _step_compiled(self, v: float, omega: float) -> bool:
        """The motion of :meth:`step` by :func:`arbiter_maze.kernels.advance`."""
        grid, starts, entries = self._static.packed
        collided, x, y, th, dist, closing = kernels.advance(
            self._x, self._y, self._th, v, omega, self.dt, self.robot_radius, grid, starts, entries,
            self._closed_arr, self._door_arr, self._closed, self._transit, self._closing)
        self._steps += 1
        self._collided = collided
        if not collided:
            self._x, self._y, self._th = x, y, th
            self._odometer += dist
            if closing:
                for i in self._closing[:closing].tolist():
                    self._close(i)
        return collided

    def _update_doors(self, path: list[tuple[float, float]]) -> None:
        x, y = path[-1]
        reach = 0.5 + math.hypot(x - path[0][0], y - path[0][1])
        for i, (a, b) in enumerate(self._doors):
            if self._closed[i]:
                continue
            if not self._transit[i] and (
                    min(a[0], b[0]) - reach > x or x > max(a[0], b[0]) + reach
                    or min(a[1], b[1]) - reach > y or y > max(a[1], b[1]) + reach):
                continue
            for p, q in zip(path, path[1:]):
                if crosses_line(p, q, a, b):
                    self._transit[i] = not self._transit[i]
            if self._transit[i] and dist_point_segment(x, y, a, b) >= self.robot_radius:
                self._close(i)

    def _close(self, i: int) -> None:
        self._transit[i] = False
        self._closed[i] = True
        self._crossed += 1
        a, b = self._doors[i]
        self._closed_segs.append((a, b))
        self._closed_arr = np.array(self._closed_segs, dtype=float).reshape(-1, 2, 2)
        self._caster = RayCaster(np.concatenate([self._static.edges, two_sided(np.array(self._closed_segs))]))
        if self._crossed == len(self._doors):
            self._completed = True

    # -- sensing ----------------------------------------------------------------------
    def _origin(self, offset: tuple[float, float]) -> tuple[float, float]:
        ox, oy = offset
        if ox == 0.0 and oy == 0.0:
            return self._x, self._y
        c, s = math.cos(self._th), math.sin(self._th)
        return self._x + c * ox - s * oy, self._y + s * ox + c * oy

    #: ``range_scan`` also takes one robot-frame origin per bearing (``offset`` of shape n x 2).
    supports_ray_origins = True

    def range_scan(self, bearings: np.ndarray, max_range: float, *,
                   offset: tuple[float, float] | np.ndarray = (0.0, 0.0)) -> np.ndarray:
        """Distances along robot-frame ``bearings`` from ``offset`` to the first solid
        geometry (walls, obstacles, closed doors); ``max_range`` where nothing is hit.

        ``offset`` is one robot-frame point, or an ``n x 2`` array of them, one per
        bearing (a ring of sonar transducers in one call)."""
        if isinstance(offset, tuple) and len(offset) == 2:
            ox, oy = self._origin(offset)
            return self._caster.scan(ox, oy, self._th, bearings, max_range)
        b = np.asarray(bearings, dtype=float)
        off = np.asarray(offset, dtype=float)
        if off.shape == (2,):
            ox, oy = self._origin((float(off[0]), float(off[1])))
            return self._caster.scan(ox, oy, self._th, b, max_range)
        if off.shape != (b.size, 2):
            raise ArbiterInputError(f"range_scan: offset: expected (x, y) or one (x, y) per bearing "
                                    f"({b.size} x 2), got shape {off.shape}")
        c, s = math.cos(self._th), math.sin(self._th)
        origins = np.empty(len(off), dtype=complex)             # real arithmetic (see raycast)
        origins.real = self._x + (c * off[:, 0] - s * off[:, 1])
        origins.imag = self._y + (s * off[:, 0] + c * off[:, 1])
        return self._caster.cast_from(origins, b.ravel() + self._th, max_range).reshape(b.shape)

    def visible_markers(self, fov: float, max_range: float, *,
                        offset: tuple[float, float] = (0.0, 0.0)) -> list[MarkerSighting]:
        """Markers of doors not yet crossed whose centre is within ``fov`` and
        ``max_range`` of the camera and in its line of sight, nearest first."""
        ox, oy = self._origin(offset)
        half = 0.5 * float(fov)
        out = []
        for i, door in enumerate(self.world.doors):
            if self._closed[i]:
                continue
            cx, cy = door.marker_center
            d = math.hypot(cx - ox, cy - oy)
            if d > max_range or d <= 1e-9:
                continue
            centre = math.atan2(cy - oy, cx - ox)
            bearing = _wrap(centre - self._th)
            if abs(bearing) > half:
                continue
            if not self._caster.clear(ox, oy, cx, cy):
                continue
            rel = [_wrap(math.atan2(py - oy, px - ox) - centre) for px, py in self._marker_pts[i]]
            width = max(rel) - min(rel)
            height = 2.0 * math.atan2(0.5 * door.marker_height, d)
            out.append(MarkerSighting(marker=i, bearing=bearing, distance=d,
                                      angular_width=width, angular_height=height))
        out.sort(key=lambda m: m.distance)
        return out
