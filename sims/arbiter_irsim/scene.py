"""A core :class:`~arbiter_core.protocols.WorldMap` as an IR-SIM world description (a dict
IR-SIM's YAML loader reads): walls as line strings, obstacles as polygons, the robot a
differential-drive disc carrying a ``lidar2d``."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arbiter_core.protocols import WorldMap

#: World names ``irsim:<world>`` open ``<world>`` in IR-SIM.
SCHEME = "irsim:"
#: IR-SIM's command limits, set far above any antibody's speeds so that IR-SIM never clips
#: a command (the robot's limits live in its antibodies, as with the maze simulator).
VEL_LIMIT = 10.0
#: Margin (m) added around the world's bounds for IR-SIM's world rectangle.
MARGIN = 1.0


@dataclass(frozen=True)
class LidarSpec:
    """The ``lidar2d`` on the robot: beams spread evenly over ``fov`` (rad), right to left."""

    beams: int = 181
    fov: float = math.pi
    max_range: float = 8.0
    offset: tuple[float, float] = (0.15, 0.0)

    @property
    def bearings(self) -> np.ndarray:
        half = self.fov / 2
        return np.linspace(-half, half, self.beams) if self.beams > 1 else np.zeros(1)


def robot_config(start: tuple[float, float, float], radius: float, lidar: LidarSpec) -> dict:
    """IR-SIM's description of the robot: diff kinematics, a disc, the lidar (no noise)."""
    return {"name": "robot", "kinematics": {"name": "diff"},
            "shape": {"name": "circle", "radius": float(radius)},
            "state": [float(v) for v in start],
            "vel_max": [VEL_LIMIT, VEL_LIMIT], "vel_min": [-VEL_LIMIT, -VEL_LIMIT],
            "sensors": [{"name": "lidar2d", "range_min": 0.0, "range_max": float(lidar.max_range),
                         "angle_range": float(lidar.fov), "number": int(lidar.beams), "noise": False,
                         "offset": [float(lidar.offset[0]), float(lidar.offset[1]), 0.0]}]}


def wall_config(segment: np.ndarray, name: str) -> dict:
    """A static line-string obstacle along one 2 x 2 segment."""
    return {"name": name, "shape": {"name": "linestring", "vertices": np.asarray(segment, float).tolist()},
            "state": [0.0, 0.0, 0.0], "static": True}


def polygon_config(polygon: np.ndarray, name: str) -> dict:
    """A static polygon obstacle."""
    return {"name": name, "shape": {"name": "polygon", "vertices": np.asarray(polygon, float).tolist()},
            "state": [0.0, 0.0, 0.0], "static": True}


def irsim_config(world: WorldMap, *, dt: float, robot_radius: float, lidar: LidarSpec) -> dict:
    """The IR-SIM world of ``world``: its bounds (plus :data:`MARGIN`), step time ``dt``,
    ``collision_mode: unobstructed`` (IR-SIM reports contacts, the adapter undoes the move:
    see :class:`~arbiter_irsim.sim.IRSimWorld`), one robot and every wall and obstacle."""
    x0, y0, x1, y1 = (float(v) for v in world.bounds)
    obstacles = [wall_config(w, f"wall_{i}") for i, w in enumerate(world.walls)]
    obstacles += [polygon_config(p, f"obstacle_{i}") for i, p in enumerate(world.obstacles)]
    return {"world": {"width": x1 - x0 + 2 * MARGIN, "height": y1 - y0 + 2 * MARGIN,
                      "offset": [x0 - MARGIN, y0 - MARGIN], "step_time": float(dt),
                      "collision_mode": "unobstructed", "control_mode": "auto"},
            "robot": [robot_config(world.start, robot_radius, lidar)],
            "obstacle": obstacles}


def marker_geometry(marker: np.ndarray) -> tuple[tuple[float, float], float]:
    """A door marker polygon's centre (mean of its corners) and height (its longest side:
    a square marker's side, as the maze simulator takes it)."""
    pts = np.asarray(marker, dtype=float)
    centre = pts.mean(axis=0)
    sides = np.linalg.norm(np.roll(pts, -1, axis=0) - pts, axis=1)
    return (float(centre[0]), float(centre[1])), float(sides.max())
