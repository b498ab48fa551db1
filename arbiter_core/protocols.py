"""What a simulator (or a real robot's driver) offers the sensor models.

Sensor plugins ask for these protocols, never for a concrete simulator; the maze
simulator in ``sims/arbiter_maze`` implements all of them, and a robot stack can
implement only the ones its sensors need.

Conventions: metres, seconds, radians. Poses are ``(x, y, theta)`` in the world
frame, theta counter-clockwise from the x axis. Bearings are in the robot frame,
0 straight ahead, positive counter-clockwise (to the robot's left).
"""
from __future__ import annotations

from collections.abc import Sequence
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

        ``offset`` is one ``(x, y)`` point for every ray, or, where the world sets
        ``supports_ray_origins = True``, an ``n x 2`` array with one origin per bearing
        (a sonar ring in one call). Returns a float array shaped like ``bearings``; a
        ray that hits nothing within ``max_range`` reads exactly ``max_range``.
        """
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
class Simulation(RangeScanner, MarkerCamera, Odometer, CollisionSensor, Protocol):
    """A world with one robot in it, stepped by the episode loop.

    ``step`` integrates one time step ``dt`` of a unicycle commanded with linear
    speed ``v`` (m/s) and angular speed ``omega`` (rad/s). A move that would make the
    robot's footprint overlap geometry does not happen and the step reports a
    collision. Crossing a door's line closes that door behind the robot; crossing
    the last one completes the episode.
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
