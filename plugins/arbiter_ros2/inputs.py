"""A bag's inputs for one robot: which topics feed which sensor model, checked and indexed.

The robot's inputs follow from what its sensors ``require`` (:mod:`arbiter_core.protocols`):
a ``RangeScanner`` sensor (the laser) reads ``scan`` (``sensor_msgs/msg/LaserScan``), a
``SonarRays`` sensor (a sonar ring) reads ``sonar`` (``sensor_msgs/msg/Range``, one topic per
transducer, ``<prefix>/N``), a ``MarkerCamera`` sensor reads ``markers``
(``visualization_msgs/msg/MarkerArray``), and the pose and odometer come from ``odom``
(``nav_msgs/msg/Odometry``). A sensor the robot lists as ``optional`` may be absent:
``--topics sonar=none``, or its default topic missing from the bag; the antigens that need
it then never present, and the drive says so once.

Time. The window runs from when every input has a message to the last message they all
have (``--start``/``--end``: seconds from the first input message, inside that span). A
gap longer than ``max_gap`` in the scan, the odometry or a sonar is an error, or, with
``skip_gaps``, a warning and a window left out; a marker message counts for ``max_gap``
only (a camera that publishes on sightings alone is not stale, it sees nothing).
"""
from __future__ import annotations

import bisect
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.protocols import MarkerCamera, Odometer, RangeScanner, SonarRays

from .bags import Bag
from .frames import BASE_FRAME, Mount
from .scans import LaserModel

#: Input roles, their default topics and ROS 2 types (``sonar`` is a prefix: ``/sonar/N``).
ROLES = {"scan": ("/scan", "sensor_msgs/msg/LaserScan"),
         "odom": ("/odom", "nav_msgs/msg/Odometry"),
         "markers": ("/markers", "visualization_msgs/msg/MarkerArray"),
         "sonar": ("/sonar", "sensor_msgs/msg/Range")}
TF_TYPE = "tf2_msgs/msg/TFMessage"
#: The longest gap (s) in an input the drive bridges with that input's last message.
MAX_GAP = 1.0
#: A message logged this close after a step's time (ns) still counts as "at" it.
TIME_TOLERANCE_NS = 1000
CUBE = 1
DELETE_ACTIONS = (2, 3)


def parse_topics(items: str | Sequence[str] | None) -> dict[str, str | None]:
    """``ROLE=/topic`` items (space- or comma-separated) as role -> topic; ``ROLE=none`` as
    role -> None (roles: scan, odom, markers, sonar (a prefix: <sonar>/N), sonar0..sonarN)."""
    text = " ".join([items] if isinstance(items, str) else list(items or []))
    out: dict[str, str | None] = {}
    for item in text.replace(",", " ").split():
        role, sep, topic = item.partition("=")
        known = role in ROLES or (role.startswith("sonar") and role[5:].isdigit())
        if not sep or not topic or not known:
            hint = " (give the bag before --topics)" if not sep else ""
            raise ArbiterInputError(f"--topics: expected ROLE=/topic or ROLE=none items, ROLE one of "
                                    f"{', '.join(ROLES)} or sonarN, got {item!r}{hint}")
        out[role] = None if topic.lower() == "none" else (topic if topic.startswith("/") else "/" + topic)
    return out


@dataclass
class Series:
    """One input's messages: log times (ns, sorted) and a value per message."""

    times: list[int]
    values: list[Any]

    def at(self, t_ns: int) -> Any:
        k = bisect.bisect_right(self.times, t_ns + TIME_TOLERANCE_NS) - 1
        return self.values[max(k, 0)]

    def fresh(self, t_ns: int, max_age_ns: int, default: Any) -> Any:
        """The latest value at ``t_ns`` if it is at most ``max_age_ns`` old, else ``default``."""
        k = bisect.bisect_right(self.times, t_ns + TIME_TOLERANCE_NS) - 1
        return self.values[k] if k >= 0 and t_ns - self.times[k] <= max_age_ns else default


@dataclass
class RobotInputs:
    """The sensor models of a robot that read a bag, by role (module docstring)."""

    robot: str
    laser: tuple[str, Any]
    sonar: tuple[str, Any] | None
    camera: tuple[str, Any] | None
    optional: Mapping[str, tuple[str, ...]]

    @classmethod
    def of(cls, spec: Any, sensors: Mapping[str, Any]) -> "RobotInputs":
        by = {proto: [(n, s) for n, s in sensors.items() if proto in getattr(type(s), "requires", ())]
              for proto in (RangeScanner, SonarRays, MarkerCamera, Odometer)}
        if len(by[RangeScanner]) != 1 or not by[Odometer]:
            raise ArbiterInputError(f"robot {spec.name!r}: a bag drives a robot with one laser (a RangeScanner "
                                    f"sensor) and odometry; it has {len(by[RangeScanner])} and {len(by[Odometer])}")
        return cls(spec.name, by[RangeScanner][0], (by[SonarRays] or [None])[0], (by[MarkerCamera] or [None])[0],
                   dict(spec.optional))

    def laser_model(self) -> LaserModel:
        s = self.laser[1]
        bearings = np.asarray(s.bearings if hasattr(s, "bearings") else s.geometry.bearings, dtype=float)
        wrapped = (bearings + math.pi) % (2 * math.pi) - math.pi
        return LaserModel(wrapped, tuple(float(v) for v in s.offset), float(s.max_range))


@dataclass
class BagInputs:
    """The bag's inputs as time series, checked against the robot's sensor models."""

    scan: Series
    odom: Series                      # (x, y, theta, path length so far)
    markers: Series | None            # list of (id, x, y, width, height) in base_link
    sonar: list[Series] | None
    windows: list[tuple[int, int]]    # (start ns, end ns) of bag time to drive
    t0: int                           # the first input message (ns): where --start and --end count from
    absent: tuple[str, ...] = ()
    notes: list[str] = field(default_factory=list)
    max_gap_ns: int = int(MAX_GAP * 1e9)

    @property
    def start_ns(self) -> int:
        return self.windows[0][0]

    @property
    def end_ns(self) -> int:
        return self.windows[-1][1]


def topic_messages(bag: Bag, role: str, topic: str, msgtype: str, hint: str) -> list:
    """The messages of ``topic`` (one line naming the topics present if it is missing)."""
    if topic not in bag.topics:
        have = ", ".join(f"{t} ({ty})" for t, ty in sorted(bag.topics.items())) or "none"
        raise ArbiterInputError(f"{bag.path}: no topic {topic!r} for the {role} input; the bag has: {have}; "
                                f"map yours with --topics {hint}=/your_topic (or {hint}=none if the robot can "
                                "run without it)")
    if bag.topics[topic] != msgtype:
        raise ArbiterInputError(f"{bag.path}: topic {topic!r} ({role}): expected {msgtype}, "
                                f"the bag has {bag.topics[topic]}")
    msgs = [m for m in bag.messages if m.topic == topic]
    if not msgs:
        raise ArbiterInputError(f"{bag.path}: topic {topic!r} ({role}) has no messages")
    return msgs


def odom_pose(msg: Any) -> tuple[float, float, float]:
    """(x, y, theta) of a nav_msgs/msg/Odometry message."""
    p = msg.pose.pose
    q = p.orientation
    th = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return float(p.position.x), float(p.position.y), th


#: How far |q|^2 of an orientation may be from 1 (tf2's own tolerance, which it refuses beyond).
QUATERNION_TOLERANCE = 0.01


def check_orientation(q: Any, what: str) -> None:
    """One line naming ``what`` (topic and time) unless the quaternion ``q`` is a unit one
    within :data:`QUATERNION_TOLERANCE` (the yaw of any other is not the recorded heading)."""
    x, y, z, w = (float(getattr(q, k)) for k in "xyzw")
    n2 = x * x + y * y + z * z + w * w
    if not (math.isfinite(n2) and abs(n2 - 1.0) <= QUATERNION_TOLERANCE):
        raise ArbiterInputError(f"{what}: pose.pose.orientation (x, y, z, w) = ({x:g}, {y:g}, {z:g}, {w:g}) is "
                                f"not a unit quaternion (x² + y² + z² + w² = {n2:g}); expected 1 within "
                                f"{QUATERNION_TOLERANCE:g}, as tf2 requires")


def odometry_series(msgs: list, where: str = "") -> Series:
    """(x, y, theta, path length so far) per Odometry message; a pose that is not finite, or
    an orientation that is not a unit quaternion, is one line naming its topic and time
    (prefixed by ``where``)."""
    out, length, last = [], 0.0, None
    for bm in msgs:
        check_orientation(bm.msg.pose.pose.orientation, f"{where}{bm.topic} at t={bm.t_ns / 1e9:.3f} s")
        x, y, th = odom_pose(bm.msg)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)):
            raise ArbiterInputError(f"{where}{bm.topic} at t={bm.t_ns / 1e9:.3f} s: the pose (x, y, yaw) = "
                                    f"({x}, {y}, {th}) is not finite")
        if last is not None:
            length += math.hypot(x - last[0], y - last[1])
        last = (x, y)
        out.append((x, y, th, length))
    return Series([m.t_ns for m in msgs], out)


def marker_cubes(msg: Any, mount_of: Any = None) -> list[tuple[int, float, float, float, float]]:
    """(id, x, y, width, height) in base_link of each CUBE being added in a MarkerArray, its
    position moved from its own frame by ``mount_of(frame)`` (the camera's mount from TF;
    None for base_link) where given."""
    out = []
    for mk in msg.markers:
        if int(mk.type) != CUBE or int(mk.action) in DELETE_ACTIONS:
            continue
        x, y = float(mk.pose.position.x), float(mk.pose.position.y)
        mount = None if mount_of is None else mount_of(str(mk.header.frame_id).lstrip("/") or BASE_FRAME)
        if mount is not None:
            r = mount.rotation
            x, y = mount.x + r[0][0] * x + r[0][1] * y, mount.y + r[1][0] * x + r[1][1] * y
        out.append((int(mk.id), x, y, float(mk.scale.y), float(mk.scale.z)))
    return out


def marker_series(msgs: list, mount_of: Any, where: str) -> Series:
    """:func:`marker_cubes` of each MarkerArray message; a cube whose position or size
    (``scale.y``, ``scale.z``) is not finite is one line naming ``where`` (the bag and
    topic), the time and the marker. (A negative width is taken: ``sighting_cube`` writes
    one for a camera nearer a marker than its half-width, where it subtends over 180 deg.)"""
    values = []
    for bm in msgs:
        cubes = marker_cubes(bm.msg, mount_of)
        for ident, x, y, width, height in cubes:
            if not all(math.isfinite(v) for v in (x, y, width, height)):
                raise ArbiterInputError(
                    f"{where} at t={bm.t_ns / 1e9:.3f} s: marker id {ident}: position (x, y) = ({x:g}, {y:g}) "
                    f"in base_link, size (scale.y, scale.z) = ({width:g}, {height:g}); expected a finite "
                    "position and size")
        values.append(cubes)
    return Series([m.t_ns for m in msgs], values)


def frame_of(msgs: list) -> str:
    return str(msgs[0].msg.header.frame_id).lstrip("/") or BASE_FRAME
