"""``arbiter drive``: a world made of recorded messages, for the closed loop's detector,
arbiter and reinforcer.

:class:`BagWorld` serves the core's protocols from a bag's inputs (:mod:`.inputs`): always
the stepping part of :class:`~arbiter_core.protocols.Simulation`'s (time, pose, odometer,
collisions) and :class:`~arbiter_core.protocols.RangeScanner` (the laser), and
:class:`~arbiter_core.protocols.SonarRays` and :class:`~arbiter_core.protocols.MarkerCamera`
only when the bag has those inputs, so that a robot with a sensor the bag cannot serve is
refused before the run and one driven without it (an ``absent`` sensor) is not. The robot's
own sensor models read it unchanged, with their simulated noise off unless asked for
(``noise=True``): real data is noisy already.

:class:`~arbiter_core.episode.Episode` runs on it exactly as on a simulator: every ``delta``
(0.5 s) of bag time the detector presents antigens, the arbiter selects, the antibody's
commands are recorded at every ``dt`` (0.1 s), and the reinforcer scores the iteration from
the readings ``delta`` later. The bag's motion does not depend on the commands (it was
recorded), so the commands are what the arbiter *would* have sent. At bag time t each input
is its latest message logged at or before t. A bag has no contact sensor and no door
counter: ``collided`` is False and ``doors_crossed`` 0 throughout, so the RL rules that read
them never fire; the marker rule's growing or centring marker does.

Markers are ``visualization_msgs/msg/MarkerArray`` CUBEs, one per marker the camera sees:
``id`` the marker, ``pose.position`` its centre in the message's frame (the camera's, placed
by TF, or ``base_link``), ``scale.y`` its width and ``scale.z`` its height (m). The camera
model gets each one's bearing and distance from its own mount, and its angular size as
``2 atan(size / 2d)``.
"""
from __future__ import annotations

import inspect
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.protocols import MarkerSighting, RangeScanner, SonarRays
from arbiter_core.registry import Registry, get_registry

from .bags import read_bag
from .frames import BASE_FRAME, FrameTree, Mount
from .inputs import (MAX_GAP, ROLES, TF_TYPE, BagInputs, RobotInputs, Series, marker_cubes, odom_pose,
                     parse_topics)
from .loading import load_inputs, sonar_topics
from .scans import LaserModel, ScanReader, range_value

#: The sensors' parameters that turn their simulated noise off, and their lazy reads.
REAL_DATA = (("noise", 0.0), ("noise_scale", 0.0), ("lazy", False))


class BagWorldCore:
    """A world of recorded messages in one window of bag time (module docstring): the stepping
    part and the laser; ``time`` runs from 0 at the window's start, ``time_limit`` is its
    length (default window: the inputs' ``start_ns`` to ``end_ns``)."""

    def __init__(self, inputs: BagInputs, window: tuple[int, int] | None = None, *,
                 laser_offset: Sequence[float], sonar_positions: Any = (), dt: float = 0.1):
        self.inputs = inputs
        self.window = (inputs.start_ns, inputs.end_ns) if window is None else window
        self.dt = float(dt)
        self.time_limit = (self.window[1] - self.window[0]) / 1e9
        self.laser_offset = (float(laser_offset[0]), float(laser_offset[1]))
        self.sonar_positions = [tuple(map(float, p)) for p in np.asarray(sonar_positions, dtype=float).reshape(-1, 2)]
        self.name = "bag"
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self._steps = 0
        self.commands: list[tuple[int, float, float]] = []

    @property
    def start_ns(self) -> int:
        return self.window[0]

    @property
    def now_ns(self) -> int:
        return self.window[0] + int(round(self._steps * self.dt * 1e9))

    @property
    def time(self) -> float:
        return self._steps * self.dt

    @property
    def pose(self) -> tuple[float, float, float]:
        return self.inputs.odom.at(self.now_ns)[:3]

    @property
    def odometer(self) -> float:
        return self.inputs.odom.at(self.now_ns)[3] - self.inputs.odom.at(self.window[0])[3]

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
        """The recorded scan from the laser model's mount, at its bearings (read on the bag's
        conventions, :mod:`.scans`)."""
        b = np.asarray(bearings, dtype=float)
        off = tuple(float(v) for v in np.asarray(offset, dtype=float).ravel())
        if math.dist(self.laser_offset, off) < 1e-9:
            r = self.inputs.scan.at(self.now_ns)
            if r.shape != b.shape:
                raise ArbiterInputError(f"bag world: the laser asked for {b.size} bearings, the scan was "
                                        f"read for {r.size}")
            return np.minimum(r, max_range)
        raise ArbiterInputError(f"bag world: no recorded range sensor at offset {off} (laser at "
                                f"{self.laser_offset})")


class _SonarBag:
    """SonarRays from the bag's ``sensor_msgs/msg/Range`` topics."""

    def range_rays(self, origins: np.ndarray, bearings: np.ndarray, max_range: float) -> np.ndarray:
        """The recorded range of the transducer at each ray's origin."""
        o = np.asarray(origins, dtype=float).reshape(-1, 2)
        out = np.empty(len(o))
        for k, pos in enumerate(self.sonar_positions):
            at = np.hypot(o[:, 0] - pos[0], o[:, 1] - pos[1]) < 1e-9
            out[at] = self.inputs.sonar[k].at(self.now_ns)
        return out


class _MarkerBag:
    """MarkerCamera from the bag's ``visualization_msgs/msg/MarkerArray``."""

    def visible_markers(self, fov: float, max_range: float, *,
                        offset: tuple[float, float] = (0.0, 0.0)) -> list[MarkerSighting]:
        """The recorded markers within ``fov`` and ``max_range`` of the camera at ``offset``,
        nearest first; none when the last message is older than the gap bound."""
        ox, oy = float(offset[0]), float(offset[1])
        out = []
        markers = self.inputs.markers
        seen = markers.fresh(self.now_ns, getattr(self.inputs, "max_gap_ns", int(MAX_GAP * 1e9)), ()) \
            if hasattr(markers, "fresh") else markers.at(self.now_ns)
        for ident, x, y, w, h in seen:
            d = math.hypot(x - ox, y - oy)
            bearing = math.atan2(y - oy, x - ox)
            if d <= 1e-9 or d > max_range or abs(bearing) > fov / 2:
                continue
            out.append(MarkerSighting(ident, bearing, d, 2.0 * math.atan2(w / 2, d), 2.0 * math.atan2(h / 2, d)))
        out.sort(key=lambda s: s.distance)
        return out


class BagWorld(_SonarBag, _MarkerBag, BagWorldCore):
    """A world of recorded messages serving every protocol a bag can (a live feed's world);
    :func:`bag_world` makes one serving only what a given bag has."""


def bag_world(inputs: BagInputs, window: tuple[int, int], robot: RobotInputs, dt: float = 0.1) -> BagWorldCore:
    """A bag world serving what ``inputs`` has: sonar rays and markers only where present."""
    mixins = ((_SonarBag,) if inputs.sonar is not None else ()) + ((_MarkerBag,) if inputs.markers is not None else ())
    cls = type("BagWorld", (*mixins, BagWorldCore), {"__module__": __name__}) if mixins else BagWorldCore
    positions = robot.sonar[1].positions if inputs.sonar is not None else ()
    return cls(inputs, window, laser_offset=robot.laser[1].offset, sonar_positions=positions, dt=dt)


def real_components(registry: Registry, robot: str, components: Mapping[str, Mapping[str, Any]] | None,
                    noise: bool = False) -> dict[str, dict[str, Any]]:
    """``components`` with every sensor's simulated noise off unless ``noise``, and its reads
    eager (the parameters of :data:`REAL_DATA` a sensor takes and is not given)."""
    out = {k: dict(v) for k, v in (components or {}).items()}
    for name in registry.get("robot", robot).sensors:
        accepted = inspect.signature(registry.get("sensor", name)).parameters
        for key, off in REAL_DATA:
            if key in accepted and key not in out.get(name, {}) and (key == "lazy" or not noise):
                out.setdefault(name, {})[key] = off
    return out


def real_sensors(registry: Registry, robot: str, components: Mapping[str, Mapping[str, Any]],
                 noise: bool = False) -> dict[str, Any]:
    """The robot's sensors made with :func:`real_components`."""
    comps = real_components(registry, robot, components, noise)
    return {name: registry.create("sensor", name, **comps.get(name, {}))
            for name in registry.get("robot", robot).sensors}


def robot_inputs(registry: Registry, robot: str, components: Mapping[str, Mapping[str, Any]] | None,
                 noise: bool = False) -> RobotInputs:
    return RobotInputs.of(registry.get("robot", robot), real_sensors(registry, robot, dict(components or {}), noise))


def laser_model(sensors: Mapping[str, Any]) -> Any:
    """The robot's laser among ``sensors``: the first that requires a RangeScanner."""
    return next((s for s in sensors.values() if RangeScanner in getattr(type(s), "requires", ())), None)


def sonar_model(sensors: Mapping[str, Any]) -> Any:
    """The robot's sonar ring among ``sensors``: the first that requires SonarRays."""
    return next((s for s in sensors.values() if SonarRays in getattr(type(s), "requires", ())), None)


def scan_ranges(msg: Any, bearings: np.ndarray, max_range: float, resample: bool = True, where: str = "scan",
                mount: Mount | None = None) -> np.ndarray | None:
    """One LaserScan read at robot-frame ``bearings`` on ROS conventions (:mod:`.scans`), the
    laser at ``mount`` (default: where the model casts from); None for a scan without any
    measurement."""
    model = LaserModel((np.asarray(bearings, dtype=float) + math.pi) % (2 * math.pi) - math.pi, (0.0, 0.0),
                       float(max_range))
    return ScanReader(model, mount or Mount(0.0, 0.0), resample).read(msg, where)


def open_bag(path: Any, *, robot: str, components: Mapping[str, Mapping[str, Any]] | None = None,
             topics: Mapping[str, str | None] | None = None, resample: bool = True, start: float | None = None,
             end: float | None = None, max_gap: float = MAX_GAP, skip_gaps: bool = False, noise: bool = False,
             laser_pose: Any = None, laser_frame: str | None = None, base_frame: str = BASE_FRAME,
             registry: Registry | None = None, warn: Any = None) -> tuple[BagInputs, RobotInputs]:
    """The bag at ``path`` read for ``robot``'s sensor models: its inputs and the robot's roles."""
    reg = registry or get_registry()
    robot_in = robot_inputs(reg, robot, components, noise)
    topics = dict(topics or {})
    wanted = {topics.get(r) or d for r, (d, _) in ROLES.items() if r != "sonar"} | {"/tf", "/tf_static"}
    wanted |= set(sonar_topics(robot_in, topics))
    bag = read_bag(path, wanted)
    inputs = load_inputs(bag, robot_in, topics, resample=resample, start=start, end=end, max_gap=max_gap,
                         skip_gaps=skip_gaps, laser_pose=laser_pose, laser_frame=laser_frame,
                         base_frame=base_frame, warn=warn or (lambda msg: None))
    return inputs, robot_in


def sighting_cube(s: MarkerSighting, offset: Sequence[float]) -> tuple[int, float, float, float, float]:
    """The (id, x, y, width, height) in the robot frame of a sighting by a camera at ``offset``:
    the inverse of the bag world's ``visible_markers`` (for writing a bag from a robot)."""
    x = float(offset[0]) + s.distance * math.cos(s.bearing)
    y = float(offset[1]) + s.distance * math.sin(s.bearing)
    return (s.marker, x, y, 2.0 * s.distance * math.tan(s.angular_width / 2),
            2.0 * s.distance * math.tan(s.angular_height / 2))


class LiveFeed:
    """The inputs of a :class:`BagWorld` filled as messages arrive (a live node's callbacks):
    ``feed(role, t_ns, msg)`` with role ``scan``, ``odom``, ``markers``, ``sonarN`` or ``tf``
    (a ``tf2_msgs/msg/TFMessage``, for the laser's mount; or give ``laser_pose``); once
    :attr:`ready` (every input has a message), :meth:`world` is the world an
    :class:`~arbiter_core.episode.Episode` runs on, iteration by iteration, as the clock goes.
    ``absent``: the robot's optional sensors it runs without (their inputs are not awaited)."""

    def __init__(self, *, robot: str, components: Mapping[str, Mapping[str, Any]] | None = None,
                 resample: bool = True, absent: Sequence[str] = (), laser_pose: Any = None,
                 noise: bool = False, registry: Registry | None = None):
        self.robot = robot_inputs(registry or get_registry(), robot, components, noise)
        self.absent = tuple(absent)
        self.resample, self._tree = resample, FrameTree()
        self._mount = None if laser_pose is None else Mount.planar(laser_pose[0], laser_pose[1],
                                                                  math.radians(laser_pose[2]))
        self._reader: ScanReader | None = None
        roles = ["scan", "odom"]
        if self.robot.camera is not None and self.robot.camera[0] not in self.absent:
            roles.append("markers")
        if self.robot.sonar is not None and self.robot.sonar[0] not in self.absent:
            roles += [f"sonar{k}" for k in range(len(self.robot.sonar[1].positions))]
        self.series = {r: Series([], []) for r in roles}
        self._length, self._last = 0.0, None

    def _scan(self, msg: Any, t_ns: int) -> Any:
        if self._reader is None:
            frame = str(msg.header.frame_id).lstrip("/") or BASE_FRAME
            mount = self._mount or self._tree.require(frame, BASE_FRAME, "feed: the scan")
            self._reader = ScanReader(self.robot.laser_model(), mount, self.resample)
        return self._reader.read(msg, f"scan at {t_ns} ns")

    def feed(self, role: str, t_ns: int, msg: Any) -> None:
        """Add one message (a decoded ROS 2 message, or any object with its fields)."""
        if role == "tf":
            self._tree.add_message(msg)
            return
        if role == "scan":
            value: Any = self._scan(msg, t_ns)
        elif role == "odom":
            x, y, th = odom_pose(msg)
            if self._last is not None:
                self._length += math.hypot(x - self._last[0], y - self._last[1])
            self._last = (x, y)
            value = (x, y, th, self._length)
        elif role == "markers" and role in self.series:
            value = marker_cubes(msg)
        elif role in self.series:
            sonar = self.robot.sonar[1]
            value = range_value(msg, sonar.min_range, sonar.max_range)
        else:
            raise ArbiterInputError(f"feed: unknown input {role!r}; expected one of tf, {', '.join(self.series)}")
        if value is not None:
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
        sonar = [s[r] for r in s if r.startswith("sonar")] or None
        inputs = BagInputs(s["scan"], s["odom"], s.get("markers"), sonar, [(start, 2 ** 62)], start,
                           self.absent, [], int(MAX_GAP * 1e9))
        world = bag_world(inputs, (start, 2 ** 62), self.robot, dt)
        world.on_command = on_command
        return world


__all__ = ["BagWorld", "BagWorldCore", "LiveFeed", "Series", "TF_TYPE", "bag_world", "laser_model", "marker_cubes",
           "odom_pose", "open_bag", "parse_topics", "real_components", "real_sensors", "robot_inputs", "scan_ranges",
           "sighting_cube", "sonar_model"]
