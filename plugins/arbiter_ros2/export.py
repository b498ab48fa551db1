"""``arbiter export DIR RUN_ID -o run.mcap``: one recorded run as ROS 2 messages in MCAP.

Stamped in simulated time (ns from the run's start), one message per state of the run (its
iterations, every ``delta``, then its end state at T where the trace has it) on each of:

- ``/odom`` (nav_msgs/msg/Odometry) and ``/tf`` (tf2_msgs/msg/TFMessage, odom -> base_link):
  the traced pose; the twist is the mean velocity to the next state;
- ``/scan`` (sensor_msgs/msg/LaserScan, in the laser's frame) and ``/sonar/N``
  (sensor_msgs/msg/Range, frames ``sonar_N``): the robot's laser and sonar models read
  (noise off) at the traced pose against the geometry of that moment, closed doors
  included, on REP 117: a beam without return is ``+inf`` (and one nearer than the laser's
  ``range_min`` is ``-inf``);
- ``/markers`` (visualization_msgs/msg/MarkerArray): the camera model's sightings of the
  cyan markers at the traced pose, one CUBE per marker in the frame ``camera`` (``id`` the
  door, ``scale.y``/``scale.z`` its width and height), an empty array when none is in view:
  the camera input of ``arbiter drive``;
- ``/cmd_vel`` (geometry_msgs/msg/Twist): the mean (v, omega) the robot achieved over the
  iteration (no message for the end state);
- ``/arbiter/state`` (std_msgs/msg/String): JSON with the fields ``arbiter drive`` writes
  (:data:`~.messages.STATE_FIELDS`; ``presenting`` is null: the trace keeps the dominant
  antigen only), one per iteration.

Plus ``/tf_static`` (base_link -> the laser, sonar_N and camera frames) once and ``/maze``
(visualization_msgs/msg/MarkerArray: walls, obstacles, doors, the cyan markers) at the
start and again at each state where a door has closed, the end state's included.

What the compact trace (``traces/*.npz``, the only trace a results directory keeps) lacks,
and so the file cannot hold: the sensor readings as the robot got them (with their noise),
the commands at 10 Hz, the set of antigens presented (only the dominant one is traced) and
the paratope over time. The ranges and sightings are therefore recomputed, and /cmd_vel is
what the robot did rather than what it was told.
"""
from __future__ import annotations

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
from .drive import robot_inputs, sighting_cube

#: What a compact trace does not hold (printed by ``arbiter export``).
MISSING = ("the compact trace keeps no sensor readings, 10 Hz commands, presented antigen sets "
           "or paratope history: /scan, /sonar/N and /markers are recomputed noise-free at the traced poses, "
           "/cmd_vel is the achieved mean velocity")
#: The frames of the sensors on base_link (a laser sensor may name its own, as ``frame``).
LASER_FRAME, CAMERA_FRAME = "laser", "camera"
WALL_RGBA = (0.9, 0.9, 0.9, 1.0)
OBSTACLE_RGBA = (0.6, 0.6, 0.6, 1.0)
OPEN_DOOR_RGBA = (0.2, 0.8, 0.2, 0.6)
CLOSED_DOOR_RGBA = (0.9, 0.2, 0.2, 1.0)


class TracedWorld:
    """The run's own world (the simulator's geometry and door rule) placed at a traced state:
    its pose and the doors closed by then (the scene's ``placed``). It serves the sensing
    protocols of the placed world (range scans, sonar rays, markers) and is no Simulation,
    so that no sensor reuses a reading across states."""

    def __init__(self, scene: Any):
        if not isinstance(scene.sim, Placement):
            raise ArbiterInputError(f"world {scene.record.get('world')!r} cannot be placed at a traced pose "
                                    "(it implements no Placement protocol); arbiter export needs it to recompute ranges")
        self.scene = scene
        self.at(0)

    def at(self, i: int) -> None:
        """Place the world at state ``i``."""
        self.world = self.scene.placed(i)
        self.pose = self.scene.pose_at(i)

    def range_scan(self, bearings: np.ndarray, max_range: float, *, offset: Any = (0.0, 0.0)) -> np.ndarray:
        """The placed world's own range scan."""
        return self.world.range_scan(bearings, max_range, offset=offset)

    def range_rays(self, origins: np.ndarray, bearings: np.ndarray, max_range: float) -> np.ndarray:
        """The placed world's own rays from many origins."""
        return self.world.range_rays(origins, bearings, max_range)

    def visible_markers(self, fov: float, max_range: float, *, offset: Any = (0.0, 0.0)) -> list:
        """The markers the placed world's camera geometry shows."""
        return self.world.visible_markers(fov, max_range, offset=offset)


def robot_sensors(scene: Any) -> tuple[Any, Any, Any]:
    """The run's laser, sonar ring and camera models (None for what the robot lacks), with the
    experiment's parameters and their noise off: the roles ``arbiter drive`` reads them in."""
    inputs = robot_inputs(scene.registry, scene.robot, scene.components)
    pick = lambda entry: None if entry is None else entry[1]  # noqa: E731
    return inputs.laser[1], pick(inputs.sonar), pick(inputs.camera)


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


def laser_frame(laser: Any) -> str:
    return str(getattr(laser, "frame", LASER_FRAME))


def _static_frames(laser: Any, sonar: Any, camera: Any) -> dict:
    tfs = [m.transform(0, "base_link", laser_frame(laser), *laser.offset, 0.0)]
    if sonar is not None:
        for k, ((x, y), b) in enumerate(zip(sonar.positions, sonar.bearings)):
            tfs.append(m.transform(0, "base_link", f"sonar_{k}", x, y, b))
    if camera is not None:
        tfs.append(m.transform(0, "base_link", CAMERA_FRAME, *camera.offset, 0.0))
    return m.tf_message(tfs)


def rep117(ranges: np.ndarray, laser: Any) -> np.ndarray:
    """A laser model's ranges on REP 117: its maximum range (no return) as +inf, and a range
    at or under its ``range_min`` (where it has one) as -inf."""
    r = np.asarray(ranges, dtype=float)
    lo = float(getattr(laser, "range_min", 0.0))
    return np.where(r >= laser.max_range, np.inf, np.where((lo > 0) & (r <= lo), -np.inf, r))


def scan_message(t_ns: int, laser: Any, world: Any, delta: float) -> dict:
    b = np.asarray(laser.bearings if hasattr(laser, "bearings") else laser.geometry.bearings, dtype=float)
    inc = float(b[1] - b[0]) if len(b) > 1 else 0.0
    return m.laser_scan(t_ns, rep117(laser.read(world).as_array(), laser), angle_min=float(b[0]),
                        angle_increment=inc, range_max=laser.max_range,
                        range_min=float(getattr(laser, "range_min", 0.0)), frame=laser_frame(laser),
                        scan_time=delta)


def markers_message(t_ns: int, camera: Any, world: Any) -> dict:
    """The camera model's sightings at the world's pose, as cubes in the camera's frame."""
    seen = world.visible_markers(math.radians(camera.fov), camera.max_range, offset=camera.offset)
    return m.marker_array([m.sighting_marker(t_ns, *sighting_cube(s, (0.0, 0.0)), frame=CAMERA_FRAME) for s in seen])


def _velocities(scene: Any) -> tuple[np.ndarray, np.ndarray]:
    """Mean (v, omega) from each state to the next (0 for the last state)."""
    poses = np.array([scene.pose_at(i) for i in range(scene.states)], dtype=float).reshape(-1, 3)
    times = np.array([scene.time_at(i) for i in range(scene.states)], dtype=float)
    v, w = np.zeros(len(poses)), np.zeros(len(poses))
    if len(poses) > 1:
        dt = np.maximum(np.diff(times), 1e-9)
        dx, dy, th = np.diff(poses[:, 0]), np.diff(poses[:, 1]), poses[:-1, 2]
        v[:-1] = (dx * np.cos(th) + dy * np.sin(th)) / dt
        w[:-1] = ((np.diff(poses[:, 2]) + math.pi) % (2 * math.pi) - math.pi) / dt
    return v, w


def _state(scene: Any, i: int) -> dict:
    t = scene.trace
    return m.state_payload(iteration=i, time=float(t["time"][i]), presenting=None, dominant=int(t["dominant"][i]),
                           alpha=int(t["alpha"][i]), chosen=int(t["chosen"][i]), tau=float(t["tau"][i]),
                           stalled=bool(t["stalled"][i]), collided=bool(t["collided"][i]),
                           S1=t["S1"][i] if "S1" in t else None,
                           concentrations=t["concentrations"][i] if "concentrations" in t else None,
                           antibodies=scene.antibodies, antigens=scene.antigens)


def export_run(scene: Any, output: str | os.PathLike) -> dict[str, int]:
    """Write the recorded run ``scene`` (what the command host's ``load_run`` gives) to the
    MCAP file ``output``; return the number of messages per topic."""
    if scene.n == 0:
        raise ArbiterInputError(f"run {scene.record['run_id']} has an empty trace")
    sensors = robot_sensors(scene)
    world = TracedWorld(scene)
    v, w = _velocities(scene)
    with McapOut(output) as out:
        out.write("/tf_static", m.TYPES["/tf_static"], 0, _static_frames(*sensors))
        out.write("/maze", m.TYPES["/maze"], 0, maze_markers(scene, 0, 0))
        for i in range(scene.states):
            _write_state(out, scene, world, i, sensors, (v[i], w[i]))
    return dict(out.counts)


def _write_state(out: McapOut, scene: Any, world: TracedWorld, i: int, sensors: tuple[Any, Any, Any],
                 vel: tuple[float, float]) -> None:
    laser, sonar, camera = sensors
    t_ns = m.seconds_ns(scene.time_at(i))
    world.at(i)
    x, y, th = world.pose
    if i and np.any(scene.door_closed_at == i):
        out.write("/maze", m.TYPES["/maze"], t_ns, maze_markers(scene, i, t_ns))
    out.write("/odom", m.TYPES["/odom"], t_ns, m.odometry(t_ns, x, y, th, *vel))
    out.write("/tf", m.TYPES["/tf"], t_ns, m.tf_message([m.transform(t_ns, "odom", "base_link", x, y, th)]))
    out.write("/scan", m.TYPES["/scan"], t_ns, scan_message(t_ns, laser, world, scene.delta))
    if sonar is not None:
        fov = math.radians(sonar.cone)
        for k, r in enumerate(sonar.read(world).as_array()):
            out.write(f"/sonar/{k}", m.TYPES["/sonar"], t_ns,
                      m.sonar_range(t_ns, r, frame=f"sonar_{k}", field_of_view=fov,
                                    min_range=sonar.min_range, max_range=sonar.max_range))
    if camera is not None:
        out.write("/markers", m.TYPES["/markers"], t_ns, markers_message(t_ns, camera, world))
    if i < scene.n:
        out.write("/cmd_vel", m.TYPES["/cmd_vel"], t_ns, m.twist(*vel))
        out.write("/arbiter/state", m.TYPES["/arbiter/state"], t_ns, m.state_message(_state(scene, i)))


def default_output(run_id: str) -> Path:
    """``<run id with / as _>.mcap`` in the working directory."""
    return Path(run_id.replace("/", "_").replace(":", "_") + ".mcap")
