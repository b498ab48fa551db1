"""``arbiter drive``: the closed loop's detector, arbiter and reinforcer on a recorded bag.

:class:`BagWorld` is a world built from recorded messages. It implements the core's
:class:`~arbiter_core.protocols.RangeScanner`, :class:`~arbiter_core.protocols.MarkerCamera`
and :class:`~arbiter_core.protocols.Odometer`, so the robot's own sensor models read it
unchanged, and the episode loop's ``step``/``time``/``pose`` so that
:class:`~arbiter_core.episode.Episode` runs on it exactly as on a simulator: every
``delta`` (0.5 s) of bag time the detector presents antigens, the arbiter selects, the
antibody's commands are recorded at every ``dt`` (0.1 s), and the reinforcer scores the
iteration from the readings ``delta`` later. The bag's motion does not depend on the
commands (it was recorded), so the commands are what the arbiter *would* have sent.

Inputs (ROS 2 types; topic names mappable with ``topics``):

- ``scan``: ``sensor_msgs/msg/LaserScan`` from the laser's mount. A scan with other beams
  than the laser model's is linearly interpolated at the model's bearings when it covers
  the model's field of view (``resample=True``), and refused otherwise. Ranges that are
  not finite, below ``range_min`` or above the model's range read the model's range.
- ``sonar``: ``sensor_msgs/msg/Range``, one topic per transducer, ``<sonar>/N`` (N = 0..7
  in the sonar model's order) or ``sonarN`` individually.
- ``odom``: ``nav_msgs/msg/Odometry``: the pose, and the odometer as the path length
  between consecutive poses.
- ``markers``: ``visualization_msgs/msg/MarkerArray`` of the cyan markers the camera sees,
  in the robot's frame (``base_link``): one CUBE per marker, ``id`` the marker's index,
  ``pose.position`` its centre, ``scale.y`` its width and ``scale.z`` its height (m); an
  empty array when none is seen. The camera model gets each one's bearing and distance
  from its own mount, and its angular size ``2 atan(size / 2d)``.

At bag time t each input is its latest message logged at or before t. A bag has no contact
sensor and no door counter: ``collided`` is False and ``doors_crossed`` 0 throughout (a robot
without bumpers), so the RL rules that read them (a collision fails; crossing a door is a
success for the marker antigen) never fire; the marker rule's growing or centring marker does.
"""
from __future__ import annotations

import bisect
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.protocols import MarkerSighting
from arbiter_core.registry import Registry, get_registry
from .bags import Bag, read_bag

#: Input topic roles, their default topic names and their ROS 2 types.
ROLES = {"scan": ("/scan", "sensor_msgs/msg/LaserScan"),
         "odom": ("/odom", "nav_msgs/msg/Odometry"),
         "markers": ("/markers", "visualization_msgs/msg/MarkerArray"),
         "sonar": ("/sonar", "sensor_msgs/msg/Range")}
#: A message logged this close after a step's time (ns) still counts as "at" it.
TIME_TOLERANCE_NS = 1000
CUBE = 1
DELETE_ACTIONS = (2, 3)


def parse_topics(text: str | None) -> dict[str, str]:
    """``"scan=/my_scan,odom=/o"`` as a role -> topic dict (roles: scan, odom, markers,
    sonar (a prefix: <sonar>/N), sonar0..sonarN (one transducer each))."""
    out: dict[str, str] = {}
    for item in (text or "").split(","):
        if not item.strip():
            continue
        role, sep, topic = item.partition("=")
        role, topic = role.strip(), topic.strip()
        known = role in ROLES or (role.startswith("sonar") and role[5:].isdigit())
        if not sep or not topic or not known:
            raise ArbiterInputError(f"--topics: expected ROLE=/topic items separated by commas, ROLE one of "
                                    f"{', '.join(ROLES)} or sonarN, got {item.strip()!r}")
        out[role] = topic if topic.startswith("/") else "/" + topic
    return out


def robot_sensors(registry: Registry, robot: str, components: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """The robot's sensors by name, with the experiment's parameters."""
    spec = registry.get("robot", robot)
    return {n: registry.create("sensor", n, **dict(components.get(n) or {})) for n in spec.sensors}


def laser_model(sensors: Mapping[str, Any]) -> Any:
    """The first sensor with ``fov``, ``samples``, ``max_range`` and ``offset`` (the laser)."""
    return next((s for s in sensors.values() if all(hasattr(s, a) for a in ("fov", "samples", "max_range", "offset"))),
                None)


def sonar_model(sensors: Mapping[str, Any]) -> Any:
    """The first sensor with transducer ``positions`` (the sonar ring)."""
    return next((s for s in sensors.values() if hasattr(s, "positions") and hasattr(s, "min_range")), None)


@dataclass
class Series:
    """One input's messages: log times (ns, sorted) and a value per message."""

    times: list[int]
    values: list[Any]

    def at(self, t_ns: int) -> Any:
        k = bisect.bisect_right(self.times, t_ns + TIME_TOLERANCE_NS) - 1
        return self.values[max(k, 0)]


def _topic(bag: Bag, role: str, topic: str, msgtype: str, hint: str) -> list:
    if topic not in bag.topics:
        have = ", ".join(f"{t} ({ty})" for t, ty in sorted(bag.topics.items())) or "none"
        raise ArbiterInputError(f"{bag.path}: no topic {topic!r} for the {role} input; the bag has: {have}; "
                                f"map yours with --topics {hint}=/your_topic")
    if bag.topics[topic] != msgtype:
        raise ArbiterInputError(f"{bag.path}: topic {topic!r} ({role}): expected {msgtype}, "
                                f"the bag has {bag.topics[topic]}")
    msgs = [m for m in bag.messages if m.topic == topic]
    if not msgs:
        raise ArbiterInputError(f"{bag.path}: topic {topic!r} ({role}) has no messages")
    return msgs


def scan_ranges(msg: Any, bearings: np.ndarray, max_range: float, resample: bool, where: str) -> np.ndarray:
    """The ranges of a LaserScan message at the laser model's ``bearings`` (module docstring)."""
    r = np.asarray(msg.ranges, dtype=float)
    n = len(r)
    a0, inc = float(msg.angle_min), float(msg.angle_increment)
    angles = a0 + inc * np.arange(n)
    bad = ~np.isfinite(r) | (r < float(msg.range_min)) | (r > min(float(msg.range_max), max_range))
    r = np.where(bad, max_range, r)
    if n == len(bearings) and np.allclose(angles, bearings, rtol=0.0, atol=1e-6):
        return r
    want = (f"the laser model has {len(bearings)} beams over [{math.degrees(bearings[0]):.2f}, "
            f"{math.degrees(bearings[-1]):.2f}] deg")
    got = f"{where}: the scan has {n} beams over [{math.degrees(angles[0]):.2f}, {math.degrees(angles[-1]):.2f}] deg"
    if not resample:
        raise ArbiterInputError(f"{got}, {want}; resampling is off")
    lo, hi = min(angles[0], angles[-1]), max(angles[0], angles[-1])
    slack = abs(inc) / 2 + 1e-9
    if n < 2 or bearings.min() < lo - slack or bearings.max() > hi + slack:
        raise ArbiterInputError(f"{got}, which does not cover the field of view: {want}")
    order = np.argsort(angles)
    return np.interp(bearings, angles[order], r[order])


@dataclass
class BagInputs:
    """The bag's inputs as time series, checked against the robot's sensor models."""

    scan: Series
    odom: Series          # (x, y, theta, path length so far)
    markers: Series       # list of (id, x, y, width, height)
    sonar: list[Series]
    start_ns: int
    end_ns: int
    notes: list[str] = field(default_factory=list)


def odom_pose(msg: Any) -> tuple[float, float, float]:
    """(x, y, theta) of a nav_msgs/msg/Odometry message."""
    p = msg.pose.pose
    q = p.orientation
    th = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return float(p.position.x), float(p.position.y), th


def _odometry(msgs: list) -> Series:
    out, length, last = [], 0.0, None
    for bm in msgs:
        x, y, th = odom_pose(bm.msg)
        if last is not None:
            length += math.hypot(x - last[0], y - last[1])
        last = (x, y)
        out.append((x, y, th, length))
    return Series([m.t_ns for m in msgs], out)


def marker_cubes(msg: Any) -> list[tuple[int, float, float, float, float]]:
    """(id, x, y, width, height) of each CUBE being added in a MarkerArray (module docstring)."""
    return [(int(mk.id), float(mk.pose.position.x), float(mk.pose.position.y), float(mk.scale.y), float(mk.scale.z))
            for mk in msg.markers if int(mk.type) == CUBE and int(mk.action) not in DELETE_ACTIONS]


def load_inputs(bag: Bag, topics: Mapping[str, str], laser: Any, sonar: Any, *, resample: bool = True,
                start: float | None = None, end: float | None = None) -> BagInputs:
    """Check and index the bag's inputs (module docstring); ``start``/``end`` are seconds of
    bag time from its first message."""
    if not bag.count:
        raise ArbiterInputError(f"{bag.path}: the bag is empty (no messages)")
    name = {r: topics.get(r, d) for r, (d, _) in ROLES.items()}
    half = math.radians(laser.fov) / 2
    bearings = np.linspace(-half, half, laser.samples) if laser.samples > 1 else np.zeros(1)
    scans = _topic(bag, "scan", name["scan"], ROLES["scan"][1], "scan")
    scan = Series([m.t_ns for m in scans],
                  [scan_ranges(m.msg, bearings, laser.max_range, resample, f"{bag.path}: {name['scan']} at "
                               f"t={m.t_ns / 1e9:.3f} s") for m in scans])
    odom = _odometry(_topic(bag, "odom", name["odom"], ROLES["odom"][1], "odom"))
    marks = _topic(bag, "markers", name["markers"], ROLES["markers"][1], "markers")
    markers = Series([m.t_ns for m in marks], [marker_cubes(m.msg) for m in marks])
    rings = []
    for k in range(0 if sonar is None else len(sonar.positions)):
        topic = topics.get(f"sonar{k}", f"{name['sonar']}/{k}")
        msgs = _topic(bag, f"sonar {k}", topic, ROLES["sonar"][1], f"sonar{k}")
        rings.append(Series([m.t_ns for m in msgs], [_sonar_value(m.msg, sonar) for m in msgs]))
    series = [scan, odom, markers, *rings]
    t0 = min(s.times[0] for s in series)
    first = max(s.times[0] for s in series)
    last = min(s.times[-1] for s in series)
    start_ns = first if start is None else t0 + int(round(start * 1e9))
    end_ns = last if end is None else t0 + int(round(end * 1e9))
    if start_ns < first - TIME_TOLERANCE_NS:
        raise ArbiterInputError(f"{bag.path}: --start {start:g} s is before every input has a message "
                                f"(from {(first - t0) / 1e9:.3f} s)")
    if end_ns <= start_ns:
        raise ArbiterInputError(f"{bag.path}: the bag window is empty (start {(start_ns - t0) / 1e9:.3f} s, "
                                f"end {(end_ns - t0) / 1e9:.3f} s)")
    return BagInputs(scan, odom, markers, rings, start_ns, end_ns)


def _sonar_value(msg: Any, sonar: Any) -> float:
    r = float(msg.range)
    return r if math.isfinite(r) else float(sonar.max_range)


class BagWorld:
    """A world of recorded messages (module docstring); ``time`` runs from 0 at ``start_ns``."""

    supports_ray_origins = False

    def __init__(self, inputs: BagInputs, *, laser_offset: Sequence[float], sonar_positions: Any = (),
                 dt: float = 0.1):
        self.inputs = inputs
        self.dt = float(dt)
        self.time_limit = (inputs.end_ns - inputs.start_ns) / 1e9
        self.laser_offset = (float(laser_offset[0]), float(laser_offset[1]))
        self.sonar_positions = [tuple(map(float, p)) for p in np.asarray(sonar_positions, dtype=float).reshape(-1, 2)]
        self.name = "bag"
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self._steps = 0
        self.commands: list[tuple[int, float, float]] = []

    @property
    def now_ns(self) -> int:
        return self.inputs.start_ns + int(round(self._steps * self.dt * 1e9))

    @property
    def time(self) -> float:
        return self._steps * self.dt

    @property
    def pose(self) -> tuple[float, float, float]:
        return self.inputs.odom.at(self.now_ns)[:3]

    @property
    def odometer(self) -> float:
        return self.inputs.odom.at(self.now_ns)[3] - self.inputs.odom.at(self.inputs.start_ns)[3]

    collided = False
    doors_crossed = 0
    n_doors = 0
    completed = False

    @property
    def done(self) -> bool:
        return self._steps * self.dt >= self.time_limit - 1e-9

    #: Called as ``on_command(t_ns, v, omega)`` at every step (a live node publishes there).
    on_command = None

    def step(self, v: float, omega: float) -> bool:
        """Record the command at the current bag time and advance one ``dt``; never a collision."""
        self.commands.append((self.now_ns, float(v), float(omega)))
        if self.on_command is not None:
            self.on_command(self.now_ns, float(v), float(omega))
        self._steps += 1
        return False

    def range_scan(self, bearings: np.ndarray, max_range: float, *, offset: Any = (0.0, 0.0)) -> np.ndarray:
        """The recorded sonar range from a transducer's position, or the recorded scan from
        the laser's (at the laser model's bearings, as :func:`load_inputs` checked)."""
        b = np.asarray(bearings, dtype=float)
        off = tuple(float(v) for v in np.asarray(offset, dtype=float).ravel())
        for k, pos in enumerate(self.sonar_positions):
            if math.dist(pos, off) < 1e-9:
                return np.full(b.shape, self.inputs.sonar[k].at(self.now_ns))
        if math.dist(self.laser_offset, off) < 1e-9:
            r = self.inputs.scan.at(self.now_ns)
            if r.shape != b.shape:
                raise ArbiterInputError(f"bag world: the laser asked for {b.size} bearings, the scan was "
                                        f"resampled to {r.size}")
            return np.minimum(r, max_range)
        raise ArbiterInputError(f"bag world: no recorded range sensor at offset {off} (laser at "
                                f"{self.laser_offset}, sonars at {self.sonar_positions})")

    def visible_markers(self, fov: float, max_range: float, *,
                        offset: tuple[float, float] = (0.0, 0.0)) -> list[MarkerSighting]:
        """The recorded markers within ``fov`` and ``max_range`` of the camera at ``offset``, nearest first."""
        ox, oy = float(offset[0]), float(offset[1])
        out = []
        for ident, x, y, w, h in self.inputs.markers.at(self.now_ns):
            d = math.hypot(x - ox, y - oy)
            bearing = math.atan2(y - oy, x - ox)
            if d <= 1e-9 or d > max_range or abs(bearing) > fov / 2:
                continue
            out.append(MarkerSighting(ident, bearing, d, 2.0 * math.atan2(w / 2, d), 2.0 * math.atan2(h / 2, d)))
        out.sort(key=lambda s: s.distance)
        return out


def sighting_cube(s: MarkerSighting, offset: Sequence[float]) -> tuple[int, float, float, float, float]:
    """The (id, x, y, width, height) in the robot frame of a sighting by a camera at ``offset``:
    the inverse of :meth:`BagWorld.visible_markers` (for writing a bag from a robot)."""
    x = float(offset[0]) + s.distance * math.cos(s.bearing)
    y = float(offset[1]) + s.distance * math.sin(s.bearing)
    return (s.marker, x, y, 2.0 * s.distance * math.tan(s.angular_width / 2),
            2.0 * s.distance * math.tan(s.angular_height / 2))


def open_bag_world(path: Any, *, robot: str, components: Mapping[str, Mapping[str, Any]] | None = None,
                   topics: Mapping[str, str] | None = None, resample: bool = True, start: float | None = None,
                   end: float | None = None, dt: float = 0.1, registry: Registry | None = None) -> BagWorld:
    """A :class:`BagWorld` of the bag at ``path`` for ``robot``'s sensor models."""
    reg = registry or get_registry()
    sensors = robot_sensors(reg, robot, components or {})
    laser, sonar = laser_model(sensors), sonar_model(sensors)
    if laser is None:
        raise ArbiterInputError(f"robot {robot!r}: no laser sensor (one with fov, samples, max_range, offset)")
    topics = dict(topics or {})
    wanted = {topics.get(r, d) for r, (d, _) in ROLES.items() if r != "sonar"}
    n_sonar = 0 if sonar is None else len(sonar.positions)
    wanted |= {topics.get(f"sonar{k}", f"{topics.get('sonar', '/sonar')}/{k}") for k in range(n_sonar)}
    bag = read_bag(path, wanted)
    inputs = load_inputs(bag, topics, laser, sonar, resample=resample, start=start, end=end)
    return BagWorld(inputs, laser_offset=laser.offset,
                    sonar_positions=() if sonar is None else sonar.positions, dt=dt)


class LiveFeed:
    """The inputs of a :class:`BagWorld` filled as messages arrive (a live node's callbacks):
    ``feed(role, t_ns, msg)`` with role ``scan``, ``odom``, ``markers`` or ``sonarN``; once
    :attr:`ready` (every input has a message), :meth:`world` is the world an
    :class:`~arbiter_core.episode.Episode` runs on, iteration by iteration, as the clock goes."""

    def __init__(self, *, robot: str, components: Mapping[str, Mapping[str, Any]] | None = None,
                 resample: bool = True, registry: Registry | None = None):
        sensors = robot_sensors(registry or get_registry(), robot, components or {})
        self.laser, self.sonar = laser_model(sensors), sonar_model(sensors)
        half = math.radians(self.laser.fov) / 2
        self._bearings = np.linspace(-half, half, self.laser.samples) if self.laser.samples > 1 else np.zeros(1)
        self.resample = resample
        self.series = {r: Series([], []) for r in ("scan", "odom", "markers")}
        self.series.update({f"sonar{k}": Series([], []) for k in range(0 if self.sonar is None else
                                                                        len(self.sonar.positions))})
        self._length, self._last = 0.0, None

    def feed(self, role: str, t_ns: int, msg: Any) -> None:
        """Add one message (a decoded ROS 2 message, or any object with its fields)."""
        if role == "scan":
            value: Any = scan_ranges(msg, self._bearings, self.laser.max_range, self.resample, f"scan at {t_ns} ns")
        elif role == "odom":
            x, y, th = odom_pose(msg)
            if self._last is not None:
                self._length += math.hypot(x - self._last[0], y - self._last[1])
            self._last = (x, y)
            value = (x, y, th, self._length)
        elif role == "markers":
            value = marker_cubes(msg)
        elif role in self.series:
            value = _sonar_value(msg, self.sonar)
        else:
            raise ArbiterInputError(f"feed: unknown input {role!r}; expected one of {', '.join(self.series)}")
        self.series[role].times.append(int(t_ns))
        self.series[role].values.append(value)

    @property
    def ready(self) -> bool:
        return all(s.times for s in self.series.values())

    def world(self, *, dt: float = 0.1, on_command: Any = None) -> BagWorld:
        """The world from the latest first message on (``time_limit`` unbounded)."""
        if not self.ready:
            missing = [r for r, s in self.series.items() if not s.times]
            raise ArbiterInputError(f"feed: no message yet on {', '.join(missing)}")
        start = max(s.times[0] for s in self.series.values())
        s = self.series
        inputs = BagInputs(s["scan"], s["odom"], s["markers"], [s[f"sonar{k}"] for k in range(len(s) - 3)],
                           start, 2 ** 62)
        world = BagWorld(inputs, laser_offset=self.laser.offset,
                         sonar_positions=() if self.sonar is None else self.sonar.positions, dt=dt)
        world.on_command = on_command
        return world
