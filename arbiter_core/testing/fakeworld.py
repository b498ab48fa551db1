"""FakeWorld: an analytic round room, a complete Simulation for checks without a simulator."""
from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from ..doors import DoorTracker
from ..errors import ArbiterInputError
from ..protocols import MarkerSighting, WorldMap
from ..simstate import SimulationState, check_command


class FakeWorld(SimulationState):
    """A round room of radius ``radius`` centred on the origin, with markers on its wall.

    A pure-Python :class:`~arbiter_core.protocols.Simulation` (with RangeScanner,
    SonarRays and MarkerCamera) whose sensing is
    analytic: a ray from inside a circle hits it at a closed-form distance, and no
    point of the wall is ever hidden from an inside point. There are no doors, so
    an episode ends at ``time_limit``. ``markers`` are the polar angles (rad) of
    square markers of side ``marker_size`` centred on the wall. :meth:`set_pose`
    places the robot anywhere its footprint fits. The state properties are
    :class:`~arbiter_core.simstate.SimulationState`'s.
    """

    name = "fake-round-room"

    def __init__(self, radius: float = 3.0, *, markers: Iterable[float] = (0.0, 2.0 * math.pi / 3),
                 marker_size: float = 0.4, dt: float = 0.1, time_limit: float = 60.0,
                 robot_radius: float = 0.25, start: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        if not radius > robot_radius > 0:
            raise ArbiterInputError(f"radius: expected > robot_radius={robot_radius} > 0, got {radius}")
        self.radius = float(radius)
        self.robot_radius = float(robot_radius)
        self.marker_angles = tuple(float(a) for a in markers)
        self.marker_size = float(marker_size)
        self.dt = float(dt)
        self.time_limit = float(time_limit)
        self.start = tuple(float(s) for s in start)
        self.doors = DoorTracker([])
        self.reset()

    # -- state ----------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        self._x, self._y, self._th = self.start
        self.reset_state()

    def set_pose(self, x: float, y: float, theta: float) -> None:
        """Put the robot at ``(x, y, theta)``; its footprint must fit in the room."""
        if math.hypot(x, y) + self.robot_radius > self.radius + 1e-12:
            raise ArbiterInputError(f"pose: ({x}, {y}) puts the robot through the wall")
        self._x, self._y, self._th = float(x), float(y), float(theta)

    def step(self, v: float, omega: float) -> bool:
        """One ``dt`` of a unicycle; a move through the wall does not happen (collision)."""
        v, omega = check_command(v, omega)
        heading = self._th + 0.5 * omega * self.dt
        nx = self._x + v * math.cos(heading) * self.dt
        ny = self._y + v * math.sin(heading) * self.dt
        turned = self._th + omega * self.dt  # a round robot can always turn on the spot
        self._th = math.atan2(math.sin(turned), math.cos(turned))
        collided = math.hypot(nx, ny) + self.robot_radius > self.radius
        self.count_step(collided, 0.0 if collided else math.hypot(nx - self._x, ny - self._y))
        if not collided:
            self._x, self._y = nx, ny
        return collided

    # -- sensing --------------------------------------------------------------
    def _origin(self, offset: tuple[float, float]) -> tuple[float, float]:
        c, s = math.cos(self._th), math.sin(self._th)
        ox, oy = float(offset[0]), float(offset[1])
        return self._x + c * ox - s * oy, self._y + s * ox + c * oy

    def range_scan(self, bearings: np.ndarray, max_range: float, *,
                   offset: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        return self._scan(bearings, max_range, offset)

    def _scan(self, bearings: np.ndarray, max_range: float, offset: tuple[float, float]) -> np.ndarray:
        b = np.asarray(bearings, dtype=float)
        ox, oy = self._origin(offset)
        phi = self._th + b
        dx, dy = np.cos(phi), np.sin(phi)
        od = ox * dx + oy * dy
        # |o + t d| = R  =>  t = -o.d + sqrt((o.d)^2 - |o|^2 + R^2), positive from inside
        t = -od + np.sqrt(np.maximum(od * od - (ox * ox + oy * oy) + self.radius ** 2, 0.0))
        return np.minimum(t, float(max_range))

    def range_rays(self, origins: np.ndarray, bearings: np.ndarray, max_range: float) -> np.ndarray:
        """One ray per robot-frame origin and bearing (:class:`~arbiter_core.protocols.SonarRays`)."""
        b = np.asarray(bearings, dtype=float).ravel()
        o = np.asarray(origins, dtype=float).reshape(-1, 2)
        return np.array([self._scan(b[k:k + 1], max_range, (o[k, 0], o[k, 1]))[0] for k in range(len(b))])

    def visible_markers(self, fov: float, max_range: float, *,
                        offset: tuple[float, float] = (0.0, 0.0)) -> list[MarkerSighting]:
        ox, oy = self._origin(offset)
        seen = []
        for k, a in enumerate(self.marker_angles):
            mx, my = self.radius * math.cos(a), self.radius * math.sin(a)
            dist = math.hypot(mx - ox, my - oy)
            if dist > max_range or dist <= 0:
                continue
            bearing = math.atan2(my - oy, mx - ox) - self._th
            bearing = math.atan2(math.sin(bearing), math.cos(bearing))
            if abs(bearing) > fov / 2:
                continue
            size = 2.0 * math.atan2(self.marker_size / 2, dist)
            seen.append(MarkerSighting(k, bearing, dist, size, size))
        seen.sort(key=lambda m: m.distance)
        return seen

    def world_map(self) -> WorldMap:
        a = np.linspace(0.0, 2 * math.pi, 65)
        pts = np.stack([self.radius * np.cos(a), self.radius * np.sin(a)], axis=1)
        walls = np.stack([pts[:-1], pts[1:]], axis=1)
        return WorldMap(self.name, (-self.radius, -self.radius, self.radius, self.radius), walls,
                        start=self.start, robot_radius=self.robot_radius)
