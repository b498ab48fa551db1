"""``arbiter export DIR RUN_ID -o run.mcap``: one recorded run as ROS 2 messages in MCAP.

Stamped in simulated time (ns from the run's start), one message per state of the run (its
iterations, every ``delta``, then its end state at T where the trace has it) on each of:

- ``/odom`` (nav_msgs/msg/Odometry) and ``/tf`` (tf2_msgs/msg/TFMessage, odom -> base_link):
  the pose; the twist is the mean velocity to the next state;
- ``/scan`` (sensor_msgs/msg/LaserScan, in the laser's frame) and ``/sonar/N``
  (sensor_msgs/msg/Range, frames ``sonar_N``): the robot's laser and sonar models read
  (noise off) at the traced pose against the geometry of that moment, closed doors
  included, on REP 117: a beam without return is ``+inf`` (and one nearer than the laser's
  ``range_min`` is ``-inf``);
- ``/markers`` (visualization_msgs/msg/MarkerArray): the camera model's sightings of the
  cyan markers at the traced pose, one CUBE per marker in the frame ``camera`` (``id`` the
  door, ``scale.y``/``scale.z`` its width and height), an empty array when none is in view:
  the camera input of ``arbiter drive``;
- ``/cmd_vel`` (geometry_msgs/msg/Twist): the antibody's commands (none for the end state);
- ``/arbiter/state`` (std_msgs/msg/String): JSON with the fields ``arbiter drive`` writes
  (:data:`~.messages.STATE_FIELDS`), one per iteration.

Plus ``/tf_static`` (base_link -> the laser, sonar_N and camera frames) once and ``/maze``
(visualization_msgs/msg/MarkerArray: walls, obstacles, doors, the cyan markers) at the
start and again at each state where a door has closed, the end state's included.

Where the run's experiment file is still there and unchanged, the run is run again
(:func:`~.states.rerun_states`: a run is a function of its seed) and the file holds the
readings the robot got (with their noise), every command at 10 Hz and the antigens
presenting, once the new run is checked to make the trace's choices. Otherwise the file
holds what the compact trace (``traces/*.npz``) allows: ranges and sightings recomputed
noise-free at the traced poses, /cmd_vel the mean velocity the robot achieved, and
``presenting`` null (only the dominant antigen is traced); ``arbiter export`` says which.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError

from . import messages as m
from .bags import McapOut
from .drive import robot_inputs, sighting_cube
from .states import RunState, rerun_states, traced_states

#: What ``arbiter export`` says of a file made from the compact trace alone, and of a re-run.
MISSING = ("the compact trace keeps no sensor readings, 10 Hz commands or presented antigen sets: /scan, "
           "/sonar/N and /markers are recomputed noise-free at the traced poses, /cmd_vel is the achieved mean "
           "velocity")
RERUN = ("the run was run again from its experiment file, with the trace's choices: /scan and /sonar/N are the "
         "readings the robot got, /cmd_vel its commands at 10 Hz")
#: The frames of the sensors on base_link (a laser sensor may name its own, as ``frame``).
LASER_FRAME, CAMERA_FRAME = "laser", "camera"
WALL_RGBA = (0.9, 0.9, 0.9, 1.0)
OBSTACLE_RGBA = (0.6, 0.6, 0.6, 1.0)
OPEN_DOOR_RGBA = (0.2, 0.8, 0.2, 0.6)
CLOSED_DOOR_RGBA = (0.9, 0.2, 0.2, 1.0)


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


def scan_message(t_ns: int, laser: Any, ranges: np.ndarray, delta: float) -> dict:
    b = np.asarray(laser.bearings if hasattr(laser, "bearings") else laser.geometry.bearings, dtype=float)
    inc = float(b[1] - b[0]) if len(b) > 1 else 0.0
    return m.laser_scan(t_ns, rep117(ranges, laser), angle_min=float(b[0]), angle_increment=inc,
                        range_max=laser.max_range, range_min=float(getattr(laser, "range_min", 0.0)),
                        frame=laser_frame(laser), scan_time=delta)


def markers_message(t_ns: int, seen: list) -> dict:
    """The camera's sightings as cubes in the camera's frame."""
    return m.marker_array([m.sighting_marker(t_ns, *sighting_cube(s, (0.0, 0.0)), frame=CAMERA_FRAME) for s in seen])


def run_states(scene: Any, task: Any = None) -> tuple[list[RunState], bool]:
    """The run's states, re-run from ``task`` where it reproduces the trace, else from the
    trace alone; and whether it was re-run."""
    robot = robot_inputs(scene.registry, scene.robot, scene.components)
    if task is not None:
        states = rerun_states(scene, task)
        if states is not None:
            return states, True
    return traced_states(scene, robot), False


def export_run(scene: Any, output: str | os.PathLike, task: Any = None) -> tuple[dict[str, int], bool]:
    """Write the recorded run ``scene`` (what the command host's ``load_run`` gives) to the
    MCAP file ``output``, re-run from its ``task`` (the host's ``run_task``) where given and
    reproducing; the number of messages per topic, and whether it was re-run."""
    if scene.n == 0:
        raise ArbiterInputError(f"run {scene.record['run_id']} has an empty trace")
    robot = robot_inputs(scene.registry, scene.robot, scene.components)
    sensors = (robot.laser[1], robot.sonar and robot.sonar[1], robot.camera and robot.camera[1])
    states, rerun = run_states(scene, task)
    with McapOut(output) as out:
        out.write("/tf_static", m.TYPES["/tf_static"], 0, _static_frames(*sensors))
        out.write("/maze", m.TYPES["/maze"], 0, maze_markers(scene, 0, 0))
        for i, state in enumerate(states):
            nxt = states[i + 1] if i + 1 < len(states) else state
            _write_state(out, scene, i, state, nxt, sensors)
    return dict(out.counts), rerun


def _write_state(out: McapOut, scene: Any, i: int, state: RunState, nxt: RunState, sensors: tuple) -> None:
    laser, sonar, camera = sensors
    t_ns = m.seconds_ns(state.time)
    x, y, th = state.pose
    dt = max(nxt.time - state.time, 1e-9)
    v = ((nxt.pose[0] - x) * math.cos(th) + (nxt.pose[1] - y) * math.sin(th)) / dt
    w = ((nxt.pose[2] - th + math.pi) % (2 * math.pi) - math.pi) / dt
    if i and np.any(scene.door_closed_at == i):
        out.write("/maze", m.TYPES["/maze"], t_ns, maze_markers(scene, i, t_ns))
    out.write("/odom", m.TYPES["/odom"], t_ns, m.odometry(t_ns, x, y, th, v, w))
    out.write("/tf", m.TYPES["/tf"], t_ns, m.tf_message([m.transform(t_ns, "odom", "base_link", x, y, th)]))
    out.write("/scan", m.TYPES["/scan"], t_ns, scan_message(t_ns, laser, state.scan, scene.delta))
    if sonar is not None:
        fov = math.radians(sonar.cone)
        for k, r in enumerate(state.sonar):
            out.write(f"/sonar/{k}", m.TYPES["/sonar"], t_ns,
                      m.sonar_range(t_ns, r, frame=f"sonar_{k}", field_of_view=fov,
                                    min_range=sonar.min_range, max_range=sonar.max_range))
    if camera is not None:
        out.write("/markers", m.TYPES["/markers"], t_ns, markers_message(t_ns, state.sightings))
    for t, cv, cw in state.commands:
        out.write("/cmd_vel", m.TYPES["/cmd_vel"], m.seconds_ns(t), m.twist(cv, cw))
    if state.decision is not None:
        payload = m.state_payload(**state.decision, antibodies=scene.antibodies, antigens=scene.antigens)
        out.write("/arbiter/state", m.TYPES["/arbiter/state"], t_ns, m.state_message(payload))


def default_output(run_id: str) -> Path:
    """``<run id with / as _>.mcap`` in the working directory."""
    return Path(run_id.replace("/", "_").replace(":", "_") + ".mcap")
