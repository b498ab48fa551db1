"""The sixteen antibodies (behaviours) of Table 2, for any robot.

Table 2 gives angular speeds in degrees per second, positive counter-clockwise
(a "left" turn: antibody 2, *slow left 15*, is +15); :meth:`command` returns
``(v, omega)`` in m/s and rad/s with the same sign, as the core expects. ``M``, the
maximum speed permitted, is the paper's 2.0 m/s (:data:`PAPER_MAX_SPEED`) unless a robot
says otherwise. :func:`table2_antibodies` makes one robot's sixteen classes: its names,
its M, and a factor on the table's fixed linear speeds (for a robot scaled down from
the paper's).
"""
from __future__ import annotations

import math
from typing import Any, ClassVar

from ..errors import ArbiterInputError
from ..interfaces import Antibody, Readings
from ..validation import check_number
from .sensing import DEG

#: The paper's maximum speed permitted, M (m/s; Table 2's footnote).
PAPER_MAX_SPEED = 2.0

#: Table 2 as (name, angular deg/s or None for variable, linear m/s or multiple of M).
#: A linear entry ("M", f) means f * M.
TABLE2: tuple[tuple[str, float | None, Any], ...] = (
    ("reverse-spin-1", -90.0, -0.15),
    ("slow-right-15", -15.0, 0.06),
    ("slow-left-15", 15.0, 0.06),
    ("fast-centre", 0.0, ("M", 0.5)),
    ("fast-left-15", 15.0, ("M", 0.5)),
    ("fast-right-15", -15.0, ("M", 0.5)),
    ("slow-right-35", -35.0, 0.06),
    ("slow-left-35", 35.0, 0.06),
    ("fast-left-35", 35.0, ("M", 0.5)),
    ("fast-right-35", -35.0, ("M", 0.5)),
    ("reverse-spin-2", 90.0, -0.15),
    ("wander-max", None, ("M", 1.0)),
    ("wander-min", None, ("M", 0.5)),
    ("track-blobs", None, ("M", 1.0)),
    ("reverse-1", -25.0, -0.15),
    ("reverse-2", 25.0, -0.15),
)

#: Indices of the antibodies that drive backwards (negative linear speed).
REVERSE_ANTIBODIES = tuple(i for i, (_, _, lin) in enumerate(TABLE2) if not isinstance(lin, tuple) and lin < 0)


def _linear(spec: Any, max_speed: float) -> float:
    return spec[1] * max_speed if isinstance(spec, tuple) else float(spec)


class FixedAntibody(Antibody):
    """A fixed (linear, angular) command, Table 2 rows 0-10, 14 and 15.

    Parameters: ``angular`` (deg/s, counter-clockwise positive) and ``linear`` (m/s)
    override the table; ``max_speed`` is M for the rows whose speed is M/2 (default the
    class's ``MAX_SPEED``). The table's fixed linear speeds are multiplied by the class's
    ``LINEAR_SCALE`` (1 for the paper's robot).
    """

    index: ClassVar[int] = -1
    MAX_SPEED: ClassVar[float] = PAPER_MAX_SPEED
    LINEAR_SCALE: ClassVar[float] = 1.0

    def __init__(self, angular: float | None = None, linear: float | None = None,
                 max_speed: float | None = None):
        _, ang, lin = TABLE2[self.index]
        self.max_speed = check_number("max_speed", self.MAX_SPEED if max_speed is None else max_speed,
                                      low=0.0, strict_low=True)
        table = lin if isinstance(lin, tuple) else lin * self.LINEAR_SCALE
        self.angular = check_number("angular", ang if angular is None else angular)
        self.linear = check_number("linear", _linear(table, self.max_speed) if linear is None else linear)
        self._cmd = (self.linear, self.angular * DEG)

    def command(self, readings: Readings) -> tuple[float, float]:
        return self._cmd

    def nominal_action(self) -> tuple[float | None, float | None]:
        """Table 2's fixed (angular deg/s, linear m/s)."""
        return self.angular, self.linear


def turn_law(error: float, gain: float, max_turn: float) -> float:
    """omega = gain * error, saturated at +-max_turn (rad/s)."""
    w = gain * error
    return max_turn if w > max_turn else (-max_turn if w < -max_turn else w)


class ReactiveAntibody(Antibody):
    """Shared parameters of antibodies 11-13: speed, turn gain, turn limit, sensor name.

    ``speed``: the linear speed as a multiple of ``max_speed`` (M, default the class's
    ``MAX_SPEED``). The turn law is omega = ``gain`` * bearing error (1/s), saturated at
    ``max_turn`` (deg/s, 90).
    """

    index: ClassVar[int] = -1
    sensor_param: ClassVar[str] = "laser"
    MAX_SPEED: ClassVar[float] = PAPER_MAX_SPEED

    def __init__(self, *, gain: float = 2.0, max_turn: float = 90.0, max_speed: float | None = None,
                 speed: float | None = None, sensor: str | None = None):
        _, _, lin = TABLE2[self.index]
        self.max_speed = check_number("max_speed", self.MAX_SPEED if max_speed is None else max_speed,
                                      low=0.0, strict_low=True)
        self.speed = check_number("speed", lin[1] if speed is None else speed)
        self.gain = check_number("gain", gain, low=0.0)
        self.max_turn = check_number("max_turn", max_turn, low=0.0) * DEG
        self.v = self.speed * self.max_speed
        sensor = self.sensor_param if sensor is None else sensor
        if not isinstance(sensor, str) or not sensor:
            raise ArbiterInputError(f"sensor: expected a sensor name, got {sensor!r}")
        self.sensor = sensor
        if (sensor,) != type(self).needs:
            self.needs = (sensor,)       # a renamed sensor: the instance's needs shadow the class's

    def nominal_action(self) -> tuple[float | None, float | None]:
        """Table 2: a variable angular speed (None) and the linear speed in m/s."""
        return None, self.v

    def _reading(self, readings: Readings) -> Any:
        try:
            return readings[self.sensor]
        except KeyError:
            raise ArbiterInputError(
                f"antibody {self.name!r}: no reading of sensor {self.sensor!r}; got {sorted(readings)}") from None


class WanderMax(ReactiveAntibody):
    """11 wander max: v = M, turning toward the bearing of Z_max (the laser's longest ray)."""

    index = 11
    needs = ("laser",)

    def command(self, readings: Readings) -> tuple[float, float]:
        return self.v, turn_law(self._reading(readings).z_max_bearing, self.gain, self.max_turn)


class WanderMin(ReactiveAntibody):
    """12 wander min: v = M/2, turning away from the bearing of Z_min.

    The target heading is directly away from the nearest return (its bearing + 180
    degrees, wrapped); an object dead ahead (bearing exactly 0) is left by turning
    right (clockwise)."""

    index = 12
    needs = ("laser",)

    def command(self, readings: Readings) -> tuple[float, float]:
        b = self._reading(readings).z_min_bearing
        error = b - math.pi if b >= 0 else b + math.pi
        return self.v, turn_law(error, self.gain, self.max_turn)


class TrackBlobs(ReactiveAntibody):
    """13 track blobs: v = M, turning toward the tracked (largest) marker's bearing;
    straight ahead when no marker is in view, or when the robot runs without its camera."""

    index = 13
    needs = ("camera",)
    sensor_param = "camera"

    def command(self, readings: Readings) -> tuple[float, float]:
        view = readings.get(self.sensor)
        blobs = view.blobs if view is not None else ()
        if not blobs:
            return self.v, 0.0
        return self.v, turn_law(blobs[0].bearing, self.gain, self.max_turn)


#: The class names of Table 2's rows, in order.
CLASS_NAMES = ("ReverseSpin1", "SlowRight15", "SlowLeft15", "FastCentre", "FastLeft15", "FastRight15",
               "SlowRight35", "SlowLeft35", "FastLeft35", "FastRight35", "ReverseSpin2", "WanderMax",
               "WanderMin", "TrackBlobs", "Reverse1", "Reverse2")
REACTIVE = {11: WanderMax, 12: WanderMin, 13: TrackBlobs}


def table2_antibodies(module: str, *, prefix: str = "", max_speed: float = PAPER_MAX_SPEED,
                      linear_scale: float = 1.0, laser: str = "laser", camera: str = "camera",
                      robot: str = "the paper's robot") -> tuple[type[Antibody], ...]:
    """One robot's sixteen antibody classes, in Table 2 order (index i = paratope row i).

    Each is registered as ``prefix`` + Table 2's name (``reverse-spin-1`` ...); its M is
    ``max_speed``; the table's fixed linear speeds are multiplied by ``linear_scale``; the
    reactive ones read the sensors named ``laser`` and ``camera``. ``module`` is the
    plugin module that binds the classes at module level (for pickling)."""
    out: list[type[Antibody]] = []
    for index, (cls_name, (name, ang, lin)) in enumerate(zip(CLASS_NAMES, TABLE2)):
        attrs: dict[str, Any] = {"name": prefix + name, "index": index, "MAX_SPEED": float(max_speed),
                                 "__module__": module}
        if index in REACTIVE:
            base: type = REACTIVE[index]
            sensor = camera if index == 13 else laser
            attrs.update(needs=(sensor,), sensor_param=sensor,
                         __doc__=f"{REACTIVE[index].__doc__.strip()} ({robot}: M = {max_speed:g} m/s)")
        else:
            base = FixedAntibody
            speed = f"{lin[1]:g} M" if isinstance(lin, tuple) else f"{lin * linear_scale:g} m/s"
            attrs.update(LINEAR_SCALE=float(linear_scale), __doc__=(
                f"{index} {name.replace('-', ' ')}: fixed {ang:+g} deg/s and {speed} (Table 2, {robot}: "
                f"M = {max_speed:g} m/s); parameters angular (deg/s), linear (m/s), max_speed (M)."))
        out.append(type(cls_name, (base,), attrs))
    return tuple(out)
