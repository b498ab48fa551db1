"""What a simulator (or a real robot's driver) offers the sensor models.

:class:`Simulation` is the minimal world the episode loop steps: time, pose, one step of
motion, collisions, odometry and doors. Everything a sensor asks of the world beyond that
is an extra protocol (:class:`RangeScanner`, :class:`SonarRays`, :class:`MarkerCamera`),
named in the sensor's ``requires``; a simulator or adapter implements the ones it can
serve (the maze simulator and the IR-SIM backend serve all three; a bag without a camera
topic serves no markers). :func:`unserved` lists what a world cannot give a robot's
sensors, so that the episode refuses the run in one line before it starts.

Conventions: metres, seconds, radians. Poses are ``(x, y, theta)`` in the world
frame, theta counter-clockwise from the x axis. Bearings are in the robot frame,
0 straight ahead, positive counter-clockwise (to the robot's left).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True, slots=True)
class MarkerSighting:
    """One marker in a camera's view: where it is and how big it looks."""

    marker: int            # index of the marker in the world
    bearing: float         # robot-frame bearing of the marker's centre (rad)
    distance: float        # distance from the camera to the marker's centre (m)
    angular_width: float   # horizontal angle the marker subtends (rad)
    angular_height: float  # vertical angle it subtends (rad), from its height in the world


@runtime_checkable
class RangeScanner(Protocol):
    """Ray casts against all geometry (walls, obstacles, closed doors)."""

    def range_scan(self, bearings: np.ndarray, max_range: float, *,
                   offset: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        """Distances along each robot-frame bearing from the point ``offset`` (robot frame).

        Returns a float array shaped like ``bearings``; a ray that hits nothing within
        ``max_range`` reads exactly ``max_range``.
        """
        ...


@runtime_checkable
class SonarRays(Protocol):
    """Rays from many origins in one call: a sonar ring, each transducer at its own mount."""

    def range_rays(self, origins: np.ndarray, bearings: np.ndarray, max_range: float) -> np.ndarray:
        """Distance along robot-frame ``bearings[k]`` from the robot-frame point
        ``origins[k]`` (``origins`` is ``n x 2``, ``bearings`` has ``n`` entries), as
        :meth:`RangeScanner.range_scan` would give for that one ray."""
        ...


@runtime_checkable
class MarkerCamera(Protocol):
    """Markers (the cyan squares in doorways) that a camera can see."""

    def visible_markers(self, fov: float, max_range: float, *,
                        offset: tuple[float, float] = (0.0, 0.0)) -> list[MarkerSighting]:
        """Markers whose centre lies within ``fov`` (total angle, centred ahead) and
        ``max_range`` of the camera at ``offset`` and is not hidden by walls or obstacles,
        nearest first."""
        ...


@runtime_checkable
class Odometer(Protocol):
    """Distance travelled."""

    @property
    def odometer(self) -> float:
        """Total path length travelled since the last reset (m)."""
        ...


@runtime_checkable
class CollisionSensor(Protocol):
    """Whether the last motion step was stopped by contact (Stage's stall flag)."""

    @property
    def collided(self) -> bool:
        ...


@runtime_checkable
class DoorStates(Protocol):
    """Which doors are closed (crossed), in the order of :attr:`WorldMap.doors`.

    Optional: a world that offers it has its door states recorded in each run's trace,
    so a replay shows them as they were."""

    @property
    def doors_closed(self) -> tuple[bool, ...]:
        ...


@runtime_checkable
class Placement(Protocol):
    """Put the robot at a pose with given doors closed, for reading the sensors there
    (the replay draws what the scanner and camera of the opened world see at each
    traced pose). Optional; time, odometer and the episode's progress are not touched."""

    def place(self, pose: tuple[float, float, float], doors_closed: "Sequence[bool]") -> None:
        ...


@dataclass(frozen=True)
class Door:
    """A doorway: the line whose crossing counts, and its marker square."""

    line: np.ndarray     # 2 x 2, the crossing line's end points
    marker: np.ndarray   # K x 2 polygon of the cyan marker square


@dataclass(frozen=True)
class WorldMap:
    """A world's static geometry, for drawing it (``arbiter render``, experiment reports)."""

    name: str
    bounds: tuple[float, float, float, float]         # xmin, ymin, xmax, ymax
    walls: np.ndarray                                  # S x 2 x 2 segments
    obstacles: list[np.ndarray] = field(default_factory=list)  # polygons, each K x 2
    doors: list[Door] = field(default_factory=list)
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    robot_radius: float = 0.25


@runtime_checkable
class Simulation(Odometer, CollisionSensor, Protocol):
    """A world with one robot in it, stepped by the episode loop: the minimal world.

    ``step`` integrates one time step ``dt`` of a unicycle commanded with linear
    speed ``v`` (m/s) and angular speed ``omega`` (rad/s). A move that would make the
    robot's footprint overlap geometry does not happen and the step reports a
    collision. Crossing a door's line closes that door behind the robot; crossing
    the last one completes the episode. The odometer is the distance the episode loop
    tells the reinforcer. What sensors query beyond this (range scans, sonar rays,
    markers) are the extra protocols a world implements as it can.
    """

    dt: float
    time_limit: float

    @property
    def time(self) -> float: ...

    @property
    def pose(self) -> tuple[float, float, float]: ...

    @property
    def doors_crossed(self) -> int: ...

    @property
    def n_doors(self) -> int: ...

    @property
    def completed(self) -> bool: ...

    @property
    def done(self) -> bool:
        """Completed, or the time limit reached."""
        ...

    def reset(self, seed: int | None = None) -> None: ...

    def step(self, v: float, omega: float) -> bool:
        """Advance one ``dt``; return True if the robot collided (and so did not move)."""
        ...

    def world_map(self) -> WorldMap: ...


#: The protocols a sensor may name in ``requires`` beyond what the episode loop needs, with
#: what each serves (for the one-line error of a world that cannot serve a robot).
SENSING_PROTOCOLS: dict[type, str] = {
    RangeScanner: "range scans from one point",
    SonarRays: "rays from many origins, as a sonar ring casts",
    MarkerCamera: "markers in a camera's view",
    Odometer: "distance travelled",
    CollisionSensor: "contact",
}


def unserved(world: object, sensors: Mapping[str, object]) -> list[tuple[str, type]]:
    """``(sensor name, protocol)`` for every protocol a sensor ``requires`` that ``world``
    does not implement, in the sensors' order."""
    return [(name, proto) for name, sensor in sensors.items()
            for proto in getattr(type(sensor), "requires", ()) if not isinstance(world, proto)]


def offered(world: object) -> list[type]:
    """The sensing protocols of :data:`SENSING_PROTOCOLS` that ``world`` implements."""
    return [proto for proto in SENSING_PROTOCOLS if isinstance(world, proto)]
