"""What a robot's sensors read, as ROS 2 topics: which topics carry a robot's inputs, the
latest messages on each, and the world a live node's episode loop runs on.

The inputs of a robot follow from its sensor models, as ``arbiter drive`` reads them: the
laser (a sensor with ``fov``, ``samples``, ``max_range``, ``offset``) reads ``/scan``, a sonar
ring (transducer ``positions``) one ``sensor_msgs/msg/Range`` topic per transducer
(``/sonar/N``), a sensor that needs the :class:`~arbiter_core.protocols.MarkerCamera` reads
``/markers`` (the cubes ``arbiter drive`` documents), and the pose and odometer come from
``/odom``. The simulator node publishes exactly these topics for the same robot.
"""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.protocols import MarkerCamera

from ..drive import BagWorld, laser_model, marker_cubes, odom_pose, scan_ranges, sonar_model
from ..messages import TYPES

#: Messages kept per input (the node reads the latest at or before its clock).
HISTORY = 64
#: A stamp this close after a time still counts as at it (ns).
TOLERANCE_NS = 1000


@dataclass(frozen=True)
class InputSpec:
    """One input of a robot: its role (``scan``, ``odom``, ``markers``, ``sonarN``), topic and type."""

    role: str
    topic: str
    ros_type: str


def camera_model(sensors: Mapping[str, Any]) -> Any:
    """The first sensor that reads markers (needs the MarkerCamera protocol), or None."""
    return next((s for s in sensors.values() if MarkerCamera in getattr(s, "requires", ())), None)


def robot_inputs(sensors: Mapping[str, Any], topics: Mapping[str, str] | None = None) -> list[InputSpec]:
    """The inputs a robot with these sensor models reads, on its topics (``topics`` maps
    roles to other names, as ``arbiter drive --topics`` does)."""
    topics = dict(topics or {})
    laser, sonar = laser_model(sensors), sonar_model(sensors)
    if laser is None:
        raise ArbiterInputError("the robot has no laser (a sensor with fov, samples, max_range and offset)")
    out = [InputSpec("scan", topics.get("scan", "/scan"), TYPES["/scan"]),
           InputSpec("odom", topics.get("odom", "/odom"), TYPES["/odom"])]
    if camera_model(sensors) is not None:
        out.append(InputSpec("markers", topics.get("markers", "/markers"), TYPES["/markers"]))
    prefix = topics.get("sonar", "/sonar")
    for k in range(0 if sonar is None else len(sonar.positions)):
        out.append(InputSpec(f"sonar{k}", topics.get(f"sonar{k}", f"{prefix}/{k}"), TYPES["/sonar"]))
    return out


class LiveSeries:
    """An input's latest values by stamp (ns), at most :data:`HISTORY` of them."""

    def __init__(self, spec: InputSpec):
        self.spec = spec
        self.times: deque[int] = deque(maxlen=HISTORY)
        self.values: deque[Any] = deque(maxlen=HISTORY)

    def add(self, t_ns: int, value: Any) -> bool:
        """Keep ``value`` stamped ``t_ns``; an older stamp than the latest is dropped (False),
        the same stamp replaces (a simulator in lockstep publishes a step again)."""
        if self.times and t_ns < self.times[-1]:
            return False
        if self.times and t_ns == self.times[-1]:
            self.values[-1] = value
            return True
        self.times.append(int(t_ns))
        self.values.append(value)
        return True

    @property
    def last_ns(self) -> int | None:
        return self.times[-1] if self.times else None

    def period_ns(self) -> int | None:
        """The shortest gap between the stamps kept (None with fewer than two)."""
        if len(self.times) < 2:
            return None
        t = np.fromiter(self.times, dtype=np.int64)
        return int(np.diff(t).min())

    def due(self, t_ns: int) -> bool:
        """Whether a message stamped at or before ``t_ns`` is still to come, going by the period."""
        period = self.period_ns()
        return period is not None and self.times[-1] + period <= t_ns + TOLERANCE_NS

    def at(self, t_ns: int) -> Any:
        """The latest value stamped at or before ``t_ns`` (the oldest kept, if all are later)."""
        times = self.times
        for k in range(len(times) - 1, -1, -1):
            if times[k] <= t_ns + TOLERANCE_NS:
                return self.values[k]
        return self.values[0]


class Odometer:
    """``/odom`` poses as (x, y, theta, path length so far): the odometer is the length of the
    path through the poses received, in stamp order."""

    def __init__(self) -> None:
        self._length, self._last = 0.0, None

    def __call__(self, msg: Any) -> tuple[float, float, float, float]:
        x, y, th = odom_pose(msg)
        if self._last is not None:
            self._length += math.hypot(x - self._last[0], y - self._last[1])
        self._last = (x, y)
        return x, y, th, self._length


def converters(sensors: Mapping[str, Any], specs: Sequence[InputSpec], resample: bool = True
               ) -> dict[str, Callable[[Any], Any]]:
    """role -> the function turning one of its messages into the value the world serves."""
    laser, sonar = laser_model(sensors), sonar_model(sensors)
    half = math.radians(laser.fov) / 2
    bearings = np.linspace(-half, half, laser.samples) if laser.samples > 1 else np.zeros(1)
    out: dict[str, Callable[[Any], Any]] = {}
    for spec in specs:
        if spec.role == "scan":
            out[spec.role] = lambda msg, t=spec.topic: scan_ranges(msg, bearings, laser.max_range, resample, t)
        elif spec.role == "odom":
            out[spec.role] = Odometer()
        elif spec.role == "markers":
            out[spec.role] = marker_cubes
        else:
            out[spec.role] = lambda msg: _sonar_range(msg, sonar.max_range)
    return out


def _sonar_range(msg: Any, max_range: float) -> float:
    r = float(msg.range)
    return r if math.isfinite(r) else float(max_range)


class LiveInputs:
    """The inputs of a live world: the attributes :class:`~arbiter_ros2.drive.BagWorld` reads."""

    def __init__(self, series: Mapping[str, LiveSeries]):
        self.series = dict(series)
        self.scan, self.odom = self.series["scan"], self.series["odom"]
        self.markers = self.series.get("markers", _NoMarkers())
        self.sonar = [self.series[r] for r in sorted((r for r in self.series if r.startswith("sonar")),
                                                     key=lambda r: int(r[5:]))]
        self.start_ns = 0
        self.end_ns = 2 ** 62


class _NoMarkers:
    @staticmethod
    def at(t_ns: int) -> list:
        return []


class LiveWorld(BagWorld):
    """The world of a live node: :class:`BagWorld`'s sensor protocols over the latest messages,
    and a clock. Time starts at ``clock()`` when the world is reset (an episode begins);
    ``step`` publishes the command (``on_command(t_ns, v, omega)``) and returns once
    ``advance(t_ns)`` has brought the inputs to the next step's time."""

    name = "ros2"

    def __init__(self, inputs: LiveInputs, *, laser_offset: Sequence[float], sonar_positions: Any,
                 dt: float, on_command: Callable[[int, float, float], None],
                 advance: Callable[[int], int], clock: Callable[[], int], time_limit: float = math.inf):
        self._clock, self._advance = clock, advance
        super().__init__(inputs, laser_offset=laser_offset, sonar_positions=sonar_positions, dt=dt)
        self.on_command = on_command
        self.time_limit = float(time_limit)

    def reset(self, seed: int | None = None) -> None:
        """Time starts now (nothing else to reset in a real world)."""
        self._now = self.inputs.start_ns = int(self._clock())
        self._odometer0 = self.inputs.odom.at(self._now)[3]
        self.steps = 0

    @property
    def now_ns(self) -> int:
        return self._now

    @property
    def time(self) -> float:
        return (self._now - self.inputs.start_ns) / 1e9

    @property
    def odometer(self) -> float:
        """The path length since the start (the history holds only the latest messages)."""
        return self.inputs.odom.at(self._now)[3] - self._odometer0

    @property
    def done(self) -> bool:
        return self.time >= self.time_limit - 1e-9

    def step(self, v: float, omega: float) -> bool:
        """Publish the command, then wait for the inputs of the next step; never a collision."""
        self.on_command(self._now, float(v), float(omega))
        self._now = self._advance(self._now + int(round(self.dt * 1e9)))
        self.steps += 1
        return False
