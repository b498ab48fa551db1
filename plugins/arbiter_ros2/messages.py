"""Builders of the ROS 2 messages arbiter exchanges, as dicts in the field layout of the
ROS 2 Humble definitions (what :mod:`mcap_ros2` serializes), and the topic conventions.

Frames: ``odom`` (the world frame of the run), ``base_link`` (the robot), ``laser`` and
``sonar_N`` (fixed on the robot, published once on ``/tf_static``). Stamps are simulated
(or bag) time in nanoseconds.
"""
from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

#: The topic -> ROS 2 type arbiter writes (and, for the inputs, reads by default).
TYPES = {
    "/scan": "sensor_msgs/msg/LaserScan",
    "/sonar": "sensor_msgs/msg/Range",            # one topic per transducer: /sonar/0 .. /sonar/7
    "/odom": "nav_msgs/msg/Odometry",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/maze": "visualization_msgs/msg/MarkerArray",
    "/markers": "visualization_msgs/msg/MarkerArray",   # the camera's view, see BagWorld
    "/arbiter/state": "std_msgs/msg/String",
}
MARKER_CUBE = 1
MARKER_LINE_LIST = 5
MARKER_ADD = 0
MARKER_DELETEALL = 3


def stamp(t_ns: int) -> dict:
    """A ``builtin_interfaces/Time`` from nanoseconds."""
    t_ns = int(t_ns)
    return {"sec": t_ns // 1_000_000_000, "nanosec": t_ns % 1_000_000_000}


def header(t_ns: int, frame: str) -> dict:
    return {"stamp": stamp(t_ns), "frame_id": frame}


def seconds_ns(t: float) -> int:
    """Simulated seconds as integer nanoseconds."""
    return int(round(float(t) * 1e9))


def quaternion(theta: float) -> dict:
    """The rotation by ``theta`` about z."""
    return {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2), "w": math.cos(theta / 2)}


def yaw(q: Any) -> float:
    """The rotation about z of a quaternion message (attributes or a dict)."""
    get = (lambda k: q[k]) if isinstance(q, Mapping) else (lambda k: getattr(q, k))
    x, y, z, w = (float(get(k)) for k in "xyzw")
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def pose(x: float, y: float, theta: float) -> dict:
    return {"position": {"x": float(x), "y": float(y), "z": 0.0}, "orientation": quaternion(theta)}


def laser_scan(t_ns: int, ranges: Sequence[float], *, angle_min: float, angle_max: float,
               range_max: float, range_min: float = 0.0, frame: str = "laser", scan_time: float = 0.0) -> dict:
    """``sensor_msgs/msg/LaserScan``: ``ranges`` evenly from ``angle_min`` to ``angle_max`` (rad)."""
    r = np.asarray(ranges, dtype=float)
    inc = (angle_max - angle_min) / (len(r) - 1) if len(r) > 1 else 0.0
    return {"header": header(t_ns, frame), "angle_min": float(angle_min), "angle_max": float(angle_max),
            "angle_increment": float(inc), "time_increment": 0.0, "scan_time": float(scan_time),
            "range_min": float(range_min), "range_max": float(range_max),
            "ranges": r.astype(np.float32).tolist(), "intensities": []}


def sonar_range(t_ns: int, value: float, *, frame: str, field_of_view: float,
                min_range: float, max_range: float) -> dict:
    """``sensor_msgs/msg/Range`` of one ultrasound transducer."""
    return {"header": header(t_ns, frame), "radiation_type": 0, "field_of_view": float(field_of_view),
            "min_range": float(min_range), "max_range": float(max_range), "range": float(value)}


def twist(v: float, omega: float) -> dict:
    """``geometry_msgs/msg/Twist``: linear x ``v`` (m/s), angular z ``omega`` (rad/s)."""
    return {"linear": {"x": float(v), "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": float(omega)}}


def odometry(t_ns: int, x: float, y: float, theta: float, v: float = 0.0, omega: float = 0.0) -> dict:
    """``nav_msgs/msg/Odometry`` of base_link in odom."""
    zeros = [0.0] * 36
    return {"header": header(t_ns, "odom"), "child_frame_id": "base_link",
            "pose": {"pose": pose(x, y, theta), "covariance": zeros},
            "twist": {"twist": twist(v, omega), "covariance": zeros}}


def transform(t_ns: int, parent: str, child: str, x: float, y: float, theta: float) -> dict:
    """One ``geometry_msgs/msg/TransformStamped``."""
    return {"header": header(t_ns, parent), "child_frame_id": child,
            "transform": {"translation": {"x": float(x), "y": float(y), "z": 0.0}, "rotation": quaternion(theta)}}


def tf_message(transforms: Iterable[dict]) -> dict:
    """``tf2_msgs/msg/TFMessage``."""
    return {"transforms": list(transforms)}


def point(x: float, y: float, z: float = 0.0) -> dict:
    return {"x": float(x), "y": float(y), "z": float(z)}


def color(r: float, g: float, b: float, a: float = 1.0) -> dict:
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def marker(t_ns: int, frame: str, ns: str, ident: int, kind: int, *, points: Sequence[dict] = (),
           pose_: dict | None = None, scale: tuple[float, float, float] = (0.05, 0.05, 0.05),
           rgba: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0), action: int = MARKER_ADD) -> dict:
    """One ``visualization_msgs/msg/Marker`` (a line list of segments, or a cube)."""
    return {"header": header(t_ns, frame), "ns": ns, "id": int(ident), "type": int(kind), "action": int(action),
            "pose": pose_ or pose(0.0, 0.0, 0.0), "scale": {"x": scale[0], "y": scale[1], "z": scale[2]},
            "color": color(*rgba), "lifetime": {"sec": 0, "nanosec": 0}, "frame_locked": False,
            "points": list(points), "colors": [], "texture_resource": "",
            "texture": {"header": header(t_ns, frame), "format": "", "data": b""},
            "uv_coordinates": [], "text": "", "mesh_resource": "",
            "mesh_file": {"filename": "", "data": b""}, "mesh_use_embedded_materials": False}


def segments_marker(t_ns: int, ns: str, ident: int, segments: np.ndarray,
                    rgba: tuple[float, float, float, float], width: float = 0.05) -> dict:
    """A LINE_LIST marker in odom drawing S x 2 x 2 ``segments``."""
    pts = [point(x, y) for seg in np.asarray(segments, dtype=float).reshape(-1, 2, 2) for x, y in seg]
    return marker(t_ns, "odom", ns, ident, MARKER_LINE_LIST, points=pts, scale=(width, 0.0, 0.0), rgba=rgba)


def marker_array(markers: Iterable[dict]) -> dict:
    """``visualization_msgs/msg/MarkerArray``."""
    return {"markers": list(markers)}


def sighting_marker(t_ns: int, ident: int, x: float, y: float, width: float, height: float,
                    frame: str = "base_link") -> dict:
    """A seen cyan marker as a CUBE in the robot's frame: centre (x, y), scale.y its width
    and scale.z its height (m): the camera input of ``arbiter drive`` (see BagWorld)."""
    return marker(t_ns, frame, "camera", ident, MARKER_CUBE, pose_=pose(x, y, 0.0),
                  scale=(0.02, float(width), float(height)), rgba=(0.0, 1.0, 1.0, 1.0))


def state_message(payload: Mapping[str, Any]) -> dict:
    """``std_msgs/msg/String`` whose ``data`` is the JSON of ``payload`` (``/arbiter/state``)."""
    return {"data": json.dumps(payload, separators=(",", ":"), sort_keys=True)}
