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

Doors follow the protocol's rule (:mod:`arbiter_core.doors`): a door the robot has
crossed closes, and its line becomes a wall for scans and motion. Crossing every door
completes the episode; its time is the task time. The state properties (time, odometer,
doors, done) are :class:`arbiter_core.simstate.SimulationState`'s.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from arbiter_core.doors import DoorTracker
from arbiter_core.errors import ArbiterInputError
from arbiter_core.geometry import wrap
from arbiter_core.protocols import MarkerSighting, WorldMap
from arbiter_core.simstate import SimulationState, check_command
from arbiter_core.validation import check_number

from . import kernels
from .geometry import SegmentGrid, end_caps
from .raycast import RayCaster
from .world import MazeWorld

#: Stage's default simulation interval (s).
DEFAULT_DT = 0.1


class _StaticGeometry:
    """What never changes in one world for one robot size: built once, shared by sims."""

    def __init__(self, world: MazeWorld, radius: float):
        edges, _ = world.solid_edges()
        n_walls = len(world.walls)
        caps = end_caps(world.walls, edges[2 * n_walls:])
        self.edges = np.concatenate([edges, caps])
        self.caster = RayCaster(self.edges, np.array([d.line for d in world.doors], dtype=float).reshape(-1, 2, 2))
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


class MazeSim(SimulationState):
    """One robot in a :class:`MazeWorld` (see the module docstring).

    ``actuation_noise`` is the relative standard deviation of Gaussian noise multiplying
    the commanded v and omega at every step (0: none); it is drawn from a generator
    seeded by :meth:`reset`.
    """

    def __init__(self, world: MazeWorld, *, robot_radius: float = 0.25, time_limit: float = 1500.0,
                 dt: float | None = None, actuation_noise: float = 0.0):
        self.world = world
        self.name = world.name
        self.robot_radius = check_number("robot_radius", robot_radius, low=0.0, strict_low=True)
        self.time_limit = check_number("time_limit", time_limit, low=0.0, strict_low=True)
        self.dt = check_number("dt", dt if dt is not None else (world.dt or DEFAULT_DT), low=0.0, strict_low=True)
        self.actuation_noise = check_number("actuation_noise", actuation_noise, low=0.0)
        world.check_robot(self.robot_radius)
        self._static = _static(world, self.robot_radius)
        self.doors = DoorTracker([d.line for d in world.doors])
        self._marker_pts = [[(float(x), float(y)) for x, y in d.marker] for d in world.doors]
        self.reset()

    # -- state ------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        """Back to the start: pose, time, odometer, doors all open; reseed the noise."""
        self._x, self._y, self._th = (float(v) for v in self.world.start)
        self.reset_state()
        self._caster = self._static.caster
        self._closed_lines = self.doors.closed_lines()
        self._rng = np.random.default_rng(seed)

    def world_map(self) -> WorldMap:
        return self.world.world_map(self.robot_radius)

    def fused_world(self) -> Any:
        """This simulator as the world of a compiled episode (:mod:`arbiter_core.fused`); None
        for a subclass, whose behaviour the compiled part may not share."""
        if type(self) is not MazeSim:
            return None
        from .fused import world_part
        return world_part(self)

    def _overlaps(self, x: float, y: float) -> bool:
        grid, starts, entries = self._static.packed
        return bool(kernels.overlaps(x, y, self.robot_radius, grid, starts, entries, self._closed_lines))

    def set_pose(self, x: float, y: float, theta: float) -> None:
        """Place the robot (tests, tools); refused where the disc would overlap geometry."""
        if self._overlaps(float(x), float(y)):
            raise ArbiterInputError(f"set_pose: the robot at ({x:g}, {y:g}) would overlap geometry")
        self._x, self._y, self._th = float(x), float(y), wrap(float(theta))

    def place(self, pose: tuple[float, float, float], doors_closed: "Sequence[bool]") -> None:
        """Put the robot at ``pose`` with exactly the doors ``doors_closed`` closed
        (:class:`arbiter_core.protocols.Placement`), for reading the sensors there; no
        overlap check (a traced pose is one the robot reached), time and odometer kept."""
        closed = [bool(c) for c in doors_closed]
        if len(closed) != self.doors.n:
            raise ArbiterInputError(f"place: doors_closed: expected {self.doors.n} values, got {len(closed)}")
        x, y, theta = (float(v) for v in pose)
        self._x, self._y, self._th = x, y, wrap(theta)
        self.doors.place(closed)
        self._walls_changed()

    def _walls_changed(self) -> None:
        """The closed doors' lines as walls, for motion (scans read :attr:`doors` directly)."""
        self._closed_lines = self.doors.closed_lines()

    # -- motion -----------------------------------------------------------------------
    def step(self, v: float, omega: float) -> bool:
        """Advance one ``dt``; True if the move was refused because of contact."""
        if self.done:
            raise RuntimeError("the episode is over (completed or out of time); call reset()")
        v, omega = check_command(v, omega)
        if self.actuation_noise:
            nv, nw = self._rng.standard_normal(2)
            v *= 1.0 + self.actuation_noise * float(nv)
            omega *= 1.0 + self.actuation_noise * float(nw)
        grid, starts, entries = self._static.packed
        doors = self.doors
        collided, x, y, th, dist, closing = kernels.advance(
            self._x, self._y, self._th, v, omega, self.dt, self.robot_radius, grid, starts, entries,
            self._closed_lines, doors.lines, doors.closed, doors.transit, doors.closing)
        self.count_step(collided, dist)
        if not collided:
            self._x, self._y, self._th = float(x), float(y), float(th)
            if closing:
                doors.closed_by(closing)
                self._walls_changed()
        return collided

    # -- sensing ----------------------------------------------------------------------
    def _origin(self, offset: tuple[float, float]) -> tuple[float, float]:
        ox, oy = offset
        if ox == 0.0 and oy == 0.0:
            return self._x, self._y
        c, s = math.cos(self._th), math.sin(self._th)
        return self._x + c * ox - s * oy, self._y + s * ox + c * oy

    def range_scan(self, bearings: np.ndarray, max_range: float, *,
                   offset: tuple[float, float] | np.ndarray = (0.0, 0.0)) -> np.ndarray:
        """Distances along robot-frame ``bearings`` from ``offset`` to the first solid
        geometry (walls, obstacles, closed doors); ``max_range`` where nothing is hit.

        ``offset`` is one robot-frame point, or an ``n x 2`` array of them, one per
        bearing (a ring of sonar transducers in one call)."""
        if isinstance(offset, tuple) and len(offset) == 2:
            ox, oy = self._origin(offset)
            return self._caster.scan(ox, oy, self._th, bearings, max_range, self.doors.closed)
        b = np.asarray(bearings, dtype=float)
        off = np.asarray(offset, dtype=float)
        if off.shape == (2,):
            ox, oy = self._origin((float(off[0]), float(off[1])))
            return self._caster.scan(ox, oy, self._th, b, max_range, self.doors.closed)
        if off.shape != (b.size, 2):
            raise ArbiterInputError(f"range_scan: offset: expected (x, y) or one (x, y) per bearing "
                                    f"({b.size} x 2), got shape {off.shape}")
        c, s = math.cos(self._th), math.sin(self._th)
        origins = np.empty(len(off), dtype=complex)             # real arithmetic (see raycast)
        origins.real = self._x + (c * off[:, 0] - s * off[:, 1])
        origins.imag = self._y + (s * off[:, 0] + c * off[:, 1])
        return self._caster.cast_from(origins, b.ravel() + self._th, max_range, self.doors.closed).reshape(b.shape)

    def range_rays(self, origins: np.ndarray, bearings: np.ndarray, max_range: float) -> np.ndarray:
        """:class:`~arbiter_core.protocols.SonarRays`: one ray per robot-frame origin and bearing."""
        return self.range_scan(bearings, max_range, offset=np.asarray(origins, dtype=float))

    def visible_markers(self, fov: float, max_range: float, *,
                        offset: tuple[float, float] = (0.0, 0.0)) -> list[MarkerSighting]:
        """Markers of doors not yet crossed whose centre is within ``fov`` and
        ``max_range`` of the camera and in its line of sight, nearest first."""
        ox, oy = self._origin(offset)
        half = 0.5 * float(fov)
        out = []
        closed = self.doors.closed
        for i, door in enumerate(self.world.doors):
            if closed[i]:
                continue
            cx, cy = door.marker_center
            d = math.hypot(cx - ox, cy - oy)
            if d > max_range or d <= 1e-9:
                continue
            centre = math.atan2(cy - oy, cx - ox)
            bearing = wrap(centre - self._th)
            if abs(bearing) > half:
                continue
            if not self._caster.clear(ox, oy, cx, cy, closed):
                continue
            rel = [wrap(math.atan2(py - oy, px - ox) - centre) for px, py in self._marker_pts[i]]
            width = max(rel) - min(rel)
            height = 2.0 * math.atan2(0.5 * door.marker_height, d)
            out.append(MarkerSighting(marker=i, bearing=bearing, distance=d,
                                      angular_width=width, angular_height=height))
        out.sort(key=lambda m: m.distance)
        return out
