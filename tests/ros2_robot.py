"""A scripted robot for the ROS 2 tests: the maze simulator M1 behind a driver that
publishes what its sensors measure, and a rosbag2 writer (rosbags) for what it published."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from arbiter_core import get_registry
from arbiter_core.protocols import MarkerSighting
from arbiter_ros2 import messages as m
from arbiter_ros2.drive import sighting_cube

DTYPES = {"float32": np.float32, "float64": np.float64, "uint8": np.uint8, "int8": np.int8, "octet": np.uint8,
          "int32": np.int32, "uint32": np.uint32, "int16": np.int16, "uint16": np.uint16,
          "int64": np.int64, "uint64": np.uint64}


class ScriptedRobot:
    """M1 with a driver: the laser's ranges come as float32 (LaserScan), each sonar as one
    float32 range (Range), the camera's markers as cubes (MarkerArray), the odometer as the
    path length between published poses, no bumper (a step never reports a collision) and
    no door counter.
    Every dt it appends its messages to ``log`` as (t_ns, topic, type, message dict)."""

    def __init__(self, time_limit: float):
        reg = get_registry()
        self.sim = reg.open_world("M1", time_limit=time_limit)
        self.laser = reg.create("sensor", "laser")
        self.sonar = reg.create("sensor", "sonar", lazy=False, reuse_when_still=False)
        self.camera = reg.create("sensor", "camera")
        self.dt = self.sim.dt
        self.log: list[tuple[int, str, str, dict]] = []
        self.commands: list[tuple[int, float, float]] = []
        self._sonar_at = {tuple(map(float, p)): k for k, p in enumerate(self.sonar.positions)}

    # what the episode loop uses
    time_limit = property(lambda self: self.sim.time_limit, lambda self, v: setattr(self.sim, "time_limit", v))
    time = property(lambda self: self.sim.time)
    pose = property(lambda self: self.sim.pose)
    done = property(lambda self: self.sim.done)
    completed = property(lambda self: self.sim.completed)
    doors_crossed = 0          # no door counter on a real robot (nor in a bag)
    odometer = property(lambda self: self._odometer)
    collided = False
    supports_ray_origins = False

    def reset(self, seed=None) -> None:
        self.sim.reset(seed)
        self.log, self.commands = [], []
        self._odometer, self._last = 0.0, None
        self._publish()

    def step(self, v: float, omega: float) -> bool:
        self.commands.append((self._now(), float(v), float(omega)))
        self.sim.step(v, omega)
        self._publish()
        return False

    def _now(self) -> int:
        return int(round(self.sim.time * 1e9))

    def range_scan(self, bearings, max_range, *, offset=(0.0, 0.0)):
        raw = self.sim.range_scan(bearings, max_range, offset=offset)
        k = self._sonar_at.get(tuple(map(float, offset)))
        if k is None:
            return raw.astype(np.float32).astype(float)
        value = np.float32(np.clip(raw.min(), self.sonar.min_range, self.sonar.max_range))
        return np.full(np.shape(bearings), float(value))

    def _cubes(self):
        c = self.camera
        seen = self.sim.visible_markers(math.radians(c.fov), c.max_range, offset=c.offset)
        return [sighting_cube(s, c.offset) for s in seen]

    def visible_markers(self, fov, max_range, *, offset=(0.0, 0.0)):
        out = []
        for ident, x, y, w, h in self._cubes():
            d = math.hypot(x - offset[0], y - offset[1])
            b = math.atan2(y - offset[1], x - offset[0])
            if d <= max_range and abs(b) <= fov / 2:
                out.append(MarkerSighting(ident, b, d, 2 * math.atan2(w / 2, d), 2 * math.atan2(h / 2, d)))
        return sorted(out, key=lambda s: s.distance)

    def _publish(self) -> None:
        t = self._now()
        x, y, th = self.sim.pose
        if self._last is not None:
            self._odometer += math.hypot(x - self._last[0], y - self._last[1])
        self._last = (x, y)
        half = math.radians(self.laser.fov) / 2
        scan = self.range_scan(self.laser.geometry.bearings, self.laser.max_range, offset=self.laser.offset)
        self.log.append((t, "/scan", m.TYPES["/scan"],
                         m.laser_scan(t, scan, angle_min=-half, angle_max=half, range_max=self.laser.max_range)))
        for k, r in enumerate(self.sonar.read(self).as_array()):
            self.log.append((t, f"/sonar/{k}", m.TYPES["/sonar"], m.sonar_range(
                t, r, frame=f"sonar_{k}", field_of_view=0.5, min_range=self.sonar.min_range,
                max_range=self.sonar.max_range)))
        self.log.append((t, "/odom", m.TYPES["/odom"], m.odometry(t, x, y, th)))
        cubes = [m.sighting_marker(t, i, cx, cy, w, h) for i, cx, cy, w, h in self._cubes()]
        self.log.append((t, "/markers", m.TYPES["/markers"], m.marker_array(cubes)))


def to_rosbags(store, typename: str, value):
    """A message dict as the rosbags message object of ``typename``."""
    cls = store.types[typename]
    fields = dict(store.fielddefs[typename][1])
    return cls(**{name: _convert(store, spec, value[name]) for name, spec in fields.items()})


def _convert(store, spec, value):
    kind, detail = spec
    if kind.name == "NAME":
        return to_rosbags(store, detail, value)
    if kind.name == "BASE":
        return value
    inner_kind, inner = detail[0]
    if inner_kind.name == "BASE" and inner[0] in DTYPES:
        if isinstance(value, (bytes, bytearray)):
            return np.frombuffer(bytes(value), dtype=np.uint8)
        return np.asarray(value, dtype=DTYPES[inner[0]])
    return [_convert(store, detail[0], v) for v in value]


def write_rosbag2(path: Path, log, storage: str = "mcap") -> None:
    """The robot's log as a rosbag2 directory written by rosbags."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        conns = {}
        for t, topic, typename, msg in log:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, typename, typestore=store)
            writer.write(conns[topic], t, store.serialize_cdr(to_rosbags(store, typename, msg), typename))
