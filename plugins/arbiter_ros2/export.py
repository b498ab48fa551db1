"""``arbiter export DIR RUN_ID -o run.mcap``: one recorded run as ROS 2 messages in MCAP.

Stamped in simulated time (ns from the run's start), one message per iteration (every
``delta``, 0.5 s) on each of:

- ``/odom`` (nav_msgs/msg/Odometry) and ``/tf`` (tf2_msgs/msg/TFMessage, odom -> base_link):
  the traced pose; the twist is the mean velocity over the iteration (next traced pose);
- ``/scan`` (sensor_msgs/msg/LaserScan, frame ``laser``) and ``/sonar/N``
  (sensor_msgs/msg/Range, frames ``sonar_N``): the robot's laser and sonar models read
  (noise off) at the traced pose against the geometry of that moment, closed doors included;
- ``/cmd_vel`` (geometry_msgs/msg/Twist): the mean (v, omega) the robot achieved over the
  iteration (zero for the last one);
- ``/arbiter/state`` (std_msgs/msg/String): JSON of the iteration's dominant antigen, alpha
  (Eq. 6), the chosen antibody, tau (Eq. 14), stall and collision flags, S1 and the
  concentrations (Eq. 13) where traced.

Plus ``/tf_static`` (base_link -> laser, sonar_N) once and ``/maze``
(visualization_msgs/msg/MarkerArray: walls, obstacles, doors, the cyan markers) at the start
and again each time a door closes.

What the compact trace (``traces/*.npz``, the only trace a results directory keeps) lacks,
and so the file cannot hold: the sensor readings as the robot got them (with their noise),
the commands at 10 Hz, the set of antigens presented (only the dominant one is traced) and
the paratope over time. The ranges are therefore recomputed, and /cmd_vel is what the
robot did rather than what it was told.
"""
from __future__ import annotations

import inspect
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.protocols import Placement

from . import messages as m
from .bags import McapOut

#: What a compact trace does not hold (printed by ``arbiter export``).
MISSING = ("the compact trace keeps no sensor readings, 10 Hz commands, presented antigen sets "
           "or paratope history: /scan and /sonar/N are recomputed noise-free at the traced poses, "
           "/cmd_vel is the achieved mean velocity")
WALL_RGBA = (0.9, 0.9, 0.9, 1.0)
OBSTACLE_RGBA = (0.6, 0.6, 0.6, 1.0)
OPEN_DOOR_RGBA = (0.2, 0.8, 0.2, 0.6)
CLOSED_DOOR_RGBA = (0.9, 0.2, 0.2, 1.0)


class TracedWorld:
    """A :class:`~arbiter_core.protocols.RangeScanner` at a traced iteration of a run: the
    run's own world (the simulator's geometry and door rule) placed at that iteration's pose
    with the doors closed by then (the scene's ``placed``)."""

    def __init__(self, scene: Any):
        if not isinstance(scene.sim, Placement):
            raise ArbiterInputError(f"world {scene.record.get('world')!r} cannot be placed at a traced pose "
                                    "(it implements no Placement protocol); arbiter export needs it to recompute ranges")
        self.scene = scene
        self.supports_ray_origins = bool(getattr(scene.sim, "supports_ray_origins", False))
        self.at(0)

    def at(self, i: int) -> None:
        """Place the world at iteration ``i``."""
        self.world = self.scene.placed(i)
        self.pose = self.scene.pose_at(i)

    def range_scan(self, bearings: np.ndarray, max_range: float, *, offset: Any = (0.0, 0.0)) -> np.ndarray:
        """The placed world's own range scan."""
        return self.world.range_scan(bearings, max_range, offset=offset)


def _make_sensor(registry: Any, name: str, params: Mapping[str, Any]) -> Any:
    """The sensor with the experiment's parameters, its noise turned off where it has one."""
    params = dict(params)
    cls = registry.get("sensor", name)
    accepted = inspect.signature(cls).parameters
    for key, off in (("noise", 0.0), ("lazy", False)):
        if key in accepted:
            params[key] = off
    return registry.create("sensor", name, **params)


def range_sensors(registry: Any, robot: str, components: Mapping[str, Mapping[str, Any]]) -> tuple[Any, Any]:
    """The robot's laser (a sensor with ``fov``, ``samples``, ``max_range``) and sonar ring
    (one with ``positions``, ``bearings``, ``cone``), or None for either it lacks."""
    laser = sonar = None
    for name in registry.get("robot", robot).sensors:
        s = _make_sensor(registry, name, components.get(name) or {})
        if laser is None and all(hasattr(s, a) for a in ("fov", "samples", "max_range")):
            laser = s
        elif sonar is None and all(hasattr(s, a) for a in ("positions", "bearings", "cone", "min_range")):
            sonar = s
    return laser, sonar


def maze_markers(scene: Any, i: int, t_ns: int) -> dict:
    """The /maze MarkerArray at iteration ``i``: walls, obstacles, doors (closed ones red)
    and the cyan markers of the doors still open."""
    wm = scene.world_map
    out = [m.segments_marker(t_ns, "walls", 0, np.asarray(wm.walls, dtype=float), WALL_RGBA)]
    edges = [np.stack([p, np.roll(p, -1, axis=0)], axis=1) for p in (np.asarray(o, float) for o in wm.obstacles)]
    if edges:
        out.append(m.segments_marker(t_ns, "obstacles", 0, np.concatenate(edges), OBSTACLE_RGBA))
    for k, door in enumerate(wm.doors):
        closed = scene.door_closed_at[k] <= i
        out.append(m.segments_marker(t_ns, "doors", k, np.asarray(door.line, float)[None],
                                     CLOSED_DOOR_RGBA if closed else OPEN_DOOR_RGBA))
        c = np.asarray(door.marker, float).mean(axis=0)
        side = float(np.linalg.norm(np.asarray(door.marker[1]) - np.asarray(door.marker[0])))
        cube = m.marker(t_ns, "odom", "door_markers", k, m.MARKER_CUBE, pose_=m.pose(c[0], c[1], 0.0),
                        scale=(side, side, side), rgba=(0.0, 1.0, 1.0, 0.8),
                        action=2 if closed else m.MARKER_ADD)
        out.append(cube)
    return m.marker_array(out)


def _static_frames(laser: Any, sonar: Any) -> dict:
    tfs = []
    if laser is not None:
        ox, oy = getattr(laser, "offset", (0.0, 0.0))
        tfs.append(m.transform(0, "base_link", "laser", ox, oy, 0.0))
    if sonar is not None:
        for k, ((x, y), b) in enumerate(zip(sonar.positions, sonar.bearings)):
            tfs.append(m.transform(0, "base_link", f"sonar_{k}", x, y, b))
    return m.tf_message(tfs)


def _velocities(trace: Mapping[str, np.ndarray], delta: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean (v, omega) over each iteration from consecutive traced poses (0 for the last)."""
    x, y, th = (np.asarray(trace[k], dtype=float) for k in ("x", "y", "theta"))
    v, w = np.zeros(len(x)), np.zeros(len(x))
    if len(x) > 1:
        dx, dy = np.diff(x), np.diff(y)
        v[:-1] = (dx * np.cos(th[:-1]) + dy * np.sin(th[:-1])) / delta
        w[:-1] = (np.diff(th) + math.pi) % (2 * math.pi) - math.pi
        w[:-1] /= delta
    return v, w


def _state(scene: Any, i: int) -> dict:
    t = scene.trace
    payload: dict[str, Any] = {
        "iteration": i, "time": float(t["time"][i]),
        "dominant": scene.antigen_name(int(t["dominant"][i])), "dominant_index": int(t["dominant"][i]),
        "alpha": scene.antibody_name(int(t["alpha"][i])), "alpha_index": int(t["alpha"][i]),
        "chosen": scene.antibody_name(int(t["chosen"][i])), "chosen_index": int(t["chosen"][i]),
        "tau": float(t["tau"][i]), "stalled": bool(t["stalled"][i]), "collided": bool(t["collided"][i]),
    }
    for key in ("S1", "concentrations"):
        payload[key] = [float(v) for v in t[key][i]] if key in t else None
    return payload


def export_run(scene: Any, output: str | os.PathLike) -> dict[str, int]:
    """Write the recorded run ``scene`` (what the command host's ``load_run`` gives) to the
    MCAP file ``output``; return the number of messages per topic."""
    if scene.n == 0:
        raise ArbiterInputError(f"run {scene.record['run_id']} has an empty trace")
    laser, sonar = range_sensors(scene.registry, scene.robot, scene.components)
    world = TracedWorld(scene)
    v, w = _velocities(scene.trace, scene.delta)
    with McapOut(output) as out:
        out.write("/tf_static", m.TYPES["/tf_static"], 0, _static_frames(laser, sonar))
        out.write("/maze", m.TYPES["/maze"], 0, maze_markers(scene, 0, 0))
        for i in range(scene.n):
            _write_iteration(out, scene, world, i, laser, sonar, (v[i], w[i]))
    return dict(out.counts)


def _write_iteration(out: McapOut, scene: Any, world: TracedWorld, i: int, laser: Any, sonar: Any,
                     vel: tuple[float, float]) -> None:
    t_ns = m.seconds_ns(scene.trace["time"][i])
    world.at(i)
    x, y, th = world.pose
    if i and np.any(scene.door_closed_at == i):
        out.write("/maze", m.TYPES["/maze"], t_ns, maze_markers(scene, i, t_ns))
    out.write("/odom", m.TYPES["/odom"], t_ns, m.odometry(t_ns, x, y, th, *vel))
    out.write("/tf", m.TYPES["/tf"], t_ns, m.tf_message([m.transform(t_ns, "odom", "base_link", x, y, th)]))
    if laser is not None:
        half = math.radians(laser.fov) / 2
        out.write("/scan", m.TYPES["/scan"], t_ns,
                  m.laser_scan(t_ns, laser.read(world).as_array(), angle_min=-half, angle_max=half,
                               range_max=laser.max_range, scan_time=scene.delta))
    if sonar is not None:
        fov = math.radians(sonar.cone)
        for k, r in enumerate(sonar.read(world).as_array()):
            out.write(f"/sonar/{k}", m.TYPES["/sonar"], t_ns,
                      m.sonar_range(t_ns, r, frame=f"sonar_{k}", field_of_view=fov,
                                    min_range=sonar.min_range, max_range=sonar.max_range))
    out.write("/cmd_vel", m.TYPES["/cmd_vel"], t_ns, m.twist(*vel))
    out.write("/arbiter/state", m.TYPES["/arbiter/state"], t_ns, m.state_message(_state(scene, i)))


def default_output(run_id: str) -> Path:
    """``<run id with / as _>.mcap`` in the working directory."""
    return Path(run_id.replace("/", "_").replace(":", "_") + ".mcap")
