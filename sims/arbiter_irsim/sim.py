"""One robot in an IR-SIM environment, behind the core's :class:`~arbiter_core.protocols.Simulation`.

Motion. ``step(v, omega)`` is one ``env.step`` of IR-SIM's differential drive (its Euler
update over ``dt``). IR-SIM then flags the robot's collision state; a step that ends in
contact is undone (the robot is put back where it was) and reports a collision: Stage's
stall, which the maze simulator has too. IR-SIM's own ``collision_mode: stop`` would
freeze the robot for the rest of the episode at the first contact instead.

Doors follow the protocol's rule (:mod:`arbiter_core.doors`, shared with the maze
simulator), judged on the move from the pose before a step to the pose after it. A door
that closes becomes a line-string obstacle added to the environment at run time
(``env.add_object``), which the lidar, the sonars, the camera's line of sight and IR-SIM's
collision check all see from then on. The state properties (time, odometer, doors, done)
are :class:`arbiter_core.simstate.SimulationState`'s.

Sensors. The laser is IR-SIM's ``lidar2d``: a :meth:`range_scan` whose bearings, range and
origin are the lidar's returns its scan (taken on demand, once per pose: the adapter takes
the lidar out of IR-SIM's per-step sensor update, as nothing reads it between iterations).
Any other ray (the sonars) is cast with IR-SIM's ray kernel
(:func:`irsim.lib.algorithm.ray_casting_2d.cast_ray_segments`) against the boundary
segments of IR-SIM's obstacles; the camera's line of sight is one such ray.
"""
from __future__ import annotations

import math
import os
import tempfile
import threading
from typing import Any

import numpy as np
import yaml

from arbiter_core.doors import DoorTracker
from arbiter_core.errors import ArbiterInputError
from arbiter_core.geometry import wrap
from arbiter_core.protocols import MarkerSighting, WorldMap
from arbiter_core.simstate import SimulationState, check_command
from arbiter_core.validation import check_number

from .extra import require_irsim
from .scene import LidarSpec, irsim_config, marker_geometry

#: IR-SIM binds the environment being built or stepped to module-level proxies (object ids,
#: parameters), so two environments must not be driven at once from two threads (Dask's
#: threaded workers): every call into IR-SIM holds this lock.
IRSIM_LOCK = threading.RLock()
#: A line of sight shorter than its target by more than this (m) is blocked.
SIGHT_TOLERANCE = 1e-9


class IRSimWorld(SimulationState):
    """A :class:`~arbiter_core.protocols.WorldMap` simulated by IR-SIM (module docstring)."""

    def __init__(self, world: WorldMap, *, name: str, dt: float, time_limit: float,
                 robot_radius: float, lidar: LidarSpec):
        self.name = name
        self.dt = check_number("dt", dt, low=0.0, strict_low=True)
        self.time_limit = check_number("time_limit", time_limit, low=0.0, strict_low=True)
        self.robot_radius = check_number("robot_radius", robot_radius, low=0.0, strict_low=True)
        self.lidar_spec = lidar
        self._map = WorldMap(name=name, bounds=world.bounds, walls=world.walls, obstacles=world.obstacles,
                             doors=world.doors, start=world.start, robot_radius=self.robot_radius)
        self._config = irsim_config(self._map, dt=self.dt, robot_radius=self.robot_radius, lidar=lidar)
        self.doors = DoorTracker([d.line for d in world.doors])
        self._markers = [marker_geometry(d.marker) for d in world.doors]
        self._marker_pts = [[(float(x), float(y)) for x, y in d.marker] for d in world.doors]
        self.env = None
        self._lidar_bearings: np.ndarray | None = None
        self.reset()

    # -- the IR-SIM environment --------------------------------------------------------
    def _make_env(self, seed: int | None) -> Any:
        irsim = require_irsim()
        fd, path = tempfile.mkstemp(suffix=".yaml", prefix="arbiter-irsim-")
        try:
            with os.fdopen(fd, "w") as fh:
                yaml.safe_dump(self._config, fh)
            with IRSIM_LOCK:
                return irsim.make(path, headless=True, log_level="ERROR", seed=seed)
        finally:
            os.unlink(path)

    def reset(self, seed: int | None = None) -> None:
        """A fresh IR-SIM environment: the robot at the start, every door open."""
        self.env = self._make_env(seed)
        self.robot = self.env.robot_list[0]
        self.lidar = self.robot.sensors[0]
        self.robot.sensors = []          # scanned on demand (module docstring)
        self.reset_state()
        self._scanned_at: tuple | None = None
        self._segments = self._obstacle_segments()

    def _obstacle_segments(self) -> tuple[np.ndarray, np.ndarray]:
        from irsim.lib.algorithm.ray_casting_2d import boundary_segments

        geoms = [obj.geometry for obj in self.env.obstacle_list]
        return boundary_segments(geoms) if geoms else (np.empty((0, 2)), np.empty((0, 2)))

    # -- state -------------------------------------------------------------------------
    @property
    def pose(self) -> tuple[float, float, float]:
        s = self.robot.state
        return (float(s[0, 0]), float(s[1, 0]), float(s[2, 0]))

    def world_map(self) -> WorldMap:
        return self._map

    def set_pose(self, x: float, y: float, theta: float) -> None:
        """Place the robot (tests, tools); refused where IR-SIM finds it in contact."""
        before = self.robot.state.copy()
        with IRSIM_LOCK:
            self.robot.set_state([float(x), float(y), wrap(float(theta))])
            overlaps = self._in_contact()
            if overlaps:
                self.robot.set_state(before)
        if overlaps:
            raise ArbiterInputError(f"set_pose: the robot at ({x:g}, {y:g}) would overlap geometry")
        self._scanned_at = None

    def _in_contact(self) -> bool:
        geom = self.robot.geometry
        return any(geom.intersects(obj.geometry) for obj in self.env.obstacle_list)

    # -- motion ------------------------------------------------------------------------
    def step(self, v: float, omega: float) -> bool:
        """One IR-SIM step of ``(v, omega)``; True (and no move) if it ended in contact."""
        if self.done:
            raise RuntimeError("the episode is over (completed or out of time); call reset()")
        v, omega = check_command(v, omega)
        before = self.robot.state.copy()
        with IRSIM_LOCK:
            self.env.step(action=np.array([[v], [omega]]))
            self._collided = bool(self.robot.collision_flag)
            if self._collided:
                self.robot.set_state(before)
        self.count_step(self._collided, abs(v) * self.dt)
        if self._collided:
            return True
        if self.doors.n and v != 0.0:
            path = np.array([[before[0, 0], before[1, 0]], self.pose[:2]], dtype=float)
            for i in self.doors.move(path, self.robot_radius):
                self._add_door(i)
        return False

    def close_door(self, i: int) -> None:
        """Close door ``i``: count it crossed and add its line to the IR-SIM world."""
        self.doors.close(i)
        self._add_door(i)

    def _add_door(self, i: int) -> None:
        """Door ``i``'s line as a line-string obstacle in the IR-SIM world."""
        a, b = self.doors.lines[i].tolist()
        with IRSIM_LOCK:
            door = self.env.create_obstacle(shape={"name": "linestring", "vertices": [a, b]},
                                            state=[0.0, 0.0, 0.0], static=True, name=f"door_{i}")
            self.env.add_object(door)
        self._segments = self._obstacle_segments()
        self._scanned_at = None

    # -- sensing -----------------------------------------------------------------------
    def _origin(self, offset: tuple[float, float]) -> tuple[float, float]:
        x, y, th = self.pose
        c, s = math.cos(th), math.sin(th)
        return x + c * offset[0] - s * offset[1], y + s * offset[0] + c * offset[1]

    def _is_lidar(self, bearings: np.ndarray, max_range: float, off: np.ndarray) -> bool:
        spec = self.lidar_spec
        if not (off.shape == (2,) and math.isclose(float(max_range), spec.max_range)
                and abs(off[0] - spec.offset[0]) < 1e-12 and abs(off[1] - spec.offset[1]) < 1e-12
                and bearings.shape == (spec.beams,)):
            return False
        if bearings is self._lidar_bearings:      # a sensor's own (read-only) bearings, checked once
            return True
        same = bool(np.allclose(bearings, self.lidar.angle_list, rtol=0.0, atol=1e-12))
        if same and not bearings.flags.writeable:
            self._lidar_bearings = bearings
        return same

    def lidar_scan(self) -> np.ndarray:
        """IR-SIM's ``lidar2d`` ranges at the current pose (right to left)."""
        key = (self.pose, self.doors.crossed)
        if self._scanned_at != key:
            with IRSIM_LOCK:
                self.lidar.step(self.robot.state[0:3])
            self._scanned_at = key
        return self.lidar.range_data.copy()

    def cast(self, origin: tuple[float, float], angles: np.ndarray, max_range: float) -> np.ndarray:
        """Ranges from a world-frame ``origin`` along world-frame ``angles`` with IR-SIM's
        ray kernel against its obstacles' boundaries (``max_range`` where nothing is hit)."""
        from irsim.lib.algorithm.ray_casting_2d import cast_ray_segments

        directions = np.column_stack((np.cos(angles), np.sin(angles)))
        ranges, _ = cast_ray_segments(np.asarray(origin, dtype=float), directions,
                                      self._segments[0], self._segments[1], float(max_range))
        return ranges

    def range_scan(self, bearings: np.ndarray, max_range: float, *,
                   offset: tuple[float, float] | np.ndarray = (0.0, 0.0)) -> np.ndarray:
        """Distances along robot-frame ``bearings`` from ``offset`` (one point, or one per
        bearing) to IR-SIM's geometry; the lidar's own scan where the rays are its beams."""
        b = np.asarray(bearings, dtype=float)
        off = np.asarray(offset, dtype=float)
        if self._is_lidar(b, max_range, off):
            return self.lidar_scan()
        th = self.pose[2]
        if off.shape == (2,):
            return self.cast(self._origin((float(off[0]), float(off[1]))), b.ravel() + th,
                             max_range).reshape(b.shape)
        if off.shape != (b.size, 2):
            raise ArbiterInputError(f"range_scan: offset: expected (x, y) or one (x, y) per bearing "
                                    f"({b.size} x 2), got shape {off.shape}")
        flat = b.ravel()
        out = np.array([self.cast(self._origin((float(ox), float(oy))), flat[k:k + 1] + th, max_range)[0]
                        for k, (ox, oy) in enumerate(off)])
        return out.reshape(b.shape)

    def range_rays(self, origins: np.ndarray, bearings: np.ndarray, max_range: float) -> np.ndarray:
        """:class:`~arbiter_core.protocols.SonarRays`: one ray per robot-frame origin and bearing."""
        return self.range_scan(bearings, max_range, offset=np.asarray(origins, dtype=float))

    def visible_markers(self, fov: float, max_range: float, *,
                        offset: tuple[float, float] = (0.0, 0.0)) -> list[MarkerSighting]:
        """Markers of open doors whose centre is within ``fov`` and ``max_range`` of the
        camera and in its line of sight through IR-SIM's geometry, nearest first."""
        ox, oy = self._origin(offset)
        th = self.pose[2]
        half = 0.5 * float(fov)
        out = []
        for i, ((cx, cy), height) in enumerate(self._markers):
            if self.doors.closed[i]:
                continue
            d = math.hypot(cx - ox, cy - oy)
            if d > max_range or d <= 1e-9:
                continue
            centre = math.atan2(cy - oy, cx - ox)
            bearing = wrap(centre - th)
            if abs(bearing) > half:
                continue
            if self.cast((ox, oy), np.array([centre]), d)[0] < d - SIGHT_TOLERANCE:
                continue
            rel = [wrap(math.atan2(py - oy, px - ox) - centre) for px, py in self._marker_pts[i]]
            out.append(MarkerSighting(marker=i, bearing=bearing, distance=d, angular_width=max(rel) - min(rel),
                                      angular_height=2.0 * math.atan2(0.5 * height, d)))
        out.sort(key=lambda m: m.distance)
        return out
