"""The sixteen antibodies (behaviours) of Table 2.

Table 2 gives angular speeds in degrees per second, positive counter-clockwise
(a "left" turn: antibody 2, *slow left 15*, is +15); :meth:`command` returns
``(v, omega)`` in m/s and rad/s with the same sign, as the core expects. ``M``, the
maximum speed permitted, is 2.0 m/s (``max_speed``).
"""
from __future__ import annotations

import math
from typing import Any, ClassVar

from arbiter_core import Antibody, ArbiterInputError, Readings
from arbiter_core.validation import check_number

from .sensing import DEG

#: Maximum speed permitted, M (m/s).
MAX_SPEED = 2.0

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
    override the table; ``max_speed`` is M for the rows whose speed is M/2.
    """

    index: ClassVar[int] = -1

    def __init__(self, angular: float | None = None, linear: float | None = None,
                 max_speed: float = MAX_SPEED):
        _, ang, lin = TABLE2[self.index]
        self.max_speed = check_number("max_speed", max_speed, low=0.0, strict_low=True)
        self.angular = check_number("angular", ang if angular is None else angular)
        self.linear = check_number("linear", _linear(lin, self.max_speed) if linear is None else linear)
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


class _Reactive(Antibody):
    """Shared parameters of antibodies 11-13: speed, turn gain, turn limit, sensor name.

    ``speed``: the linear speed as a multiple of ``max_speed`` (M). The turn law is
    omega = ``gain`` * bearing error (1/s), saturated at ``max_turn`` (deg/s, 90).
    """

    index: ClassVar[int] = -1
    sensor_param: ClassVar[str] = "laser"

    def __init__(self, *, gain: float = 2.0, max_turn: float = 90.0, max_speed: float = MAX_SPEED,
                 speed: float | None = None, sensor: str | None = None):
        _, _, lin = TABLE2[self.index]
        self.max_speed = check_number("max_speed", max_speed, low=0.0, strict_low=True)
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


class WanderMax(_Reactive):
    """11 wander max: v = M, turning toward the bearing of Z_max (the laser's longest ray)."""

    name = "wander-max"
    index = 11
    needs = ("laser",)

    def command(self, readings: Readings) -> tuple[float, float]:
        return self.v, turn_law(self._reading(readings).z_max_bearing, self.gain, self.max_turn)


class WanderMin(_Reactive):
    """12 wander min: v = M/2, turning away from the bearing of Z_min.

    The target heading is directly away from the nearest return (its bearing + 180
    degrees, wrapped); an object dead ahead (bearing exactly 0) is left by turning
    right (clockwise)."""

    name = "wander-min"
    index = 12
    needs = ("laser",)

    def command(self, readings: Readings) -> tuple[float, float]:
        b = self._reading(readings).z_min_bearing
        error = b - math.pi if b >= 0 else b + math.pi
        return self.v, turn_law(error, self.gain, self.max_turn)


class TrackBlobs(_Reactive):
    """13 track blobs: v = M, turning toward the tracked (largest) marker's bearing;
    straight ahead when no marker is in view."""

    name = "track-blobs"
    index = 13
    needs = ("camera",)
    sensor_param = "camera"

    def command(self, readings: Readings) -> tuple[float, float]:
        blobs = self._reading(readings).blobs
        if not blobs:
            return self.v, 0.0
        return self.v, turn_law(blobs[0].bearing, self.gain, self.max_turn)


def _fixed(index: int, cls_name: str) -> type[FixedAntibody]:
    name, ang, lin = TABLE2[index]
    speed = f"{lin[1]:g} M" if isinstance(lin, tuple) else f"{lin:g} m/s"
    doc = (f"{index} {name.replace('-', ' ')}: fixed {ang:+g} deg/s and {speed} (Table 2); "
           "parameters angular (deg/s), linear (m/s), max_speed (M).")
    return type(cls_name, (FixedAntibody,), {"name": name, "index": index, "__doc__": doc,
                                             "__module__": __name__})


ReverseSpin1 = _fixed(0, "ReverseSpin1")
SlowRight15 = _fixed(1, "SlowRight15")
SlowLeft15 = _fixed(2, "SlowLeft15")
FastCentre = _fixed(3, "FastCentre")
FastLeft15 = _fixed(4, "FastLeft15")
FastRight15 = _fixed(5, "FastRight15")
SlowRight35 = _fixed(6, "SlowRight35")
SlowLeft35 = _fixed(7, "SlowLeft35")
FastLeft35 = _fixed(8, "FastLeft35")
FastRight35 = _fixed(9, "FastRight35")
ReverseSpin2 = _fixed(10, "ReverseSpin2")
Reverse1 = _fixed(14, "Reverse1")
Reverse2 = _fixed(15, "Reverse2")

#: The antibody classes in Table 2 order (index i = row i = paratope row i).
ANTIBODIES: tuple[type[Antibody], ...] = (
    ReverseSpin1, SlowRight15, SlowLeft15, FastCentre, FastLeft15, FastRight15, SlowRight35,
    SlowLeft35, FastLeft35, FastRight35, ReverseSpin2, WanderMax, WanderMin, TrackBlobs,
    Reverse1, Reverse2,
)
assert tuple(c.name for c in ANTIBODIES) == tuple(r[0] for r in TABLE2)
