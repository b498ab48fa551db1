"""Odometry: the Odometry reading (total path length) and the OdometrySensor model (a robot
plugin registers a subclass with its ``name``)."""
from __future__ import annotations

from typing import Any

from ..interfaces import Sensor
from ..protocols import Odometer
from .sensing import require_protocol


class Odometry:
    """The odometer's total path length (m) at the moment of reading."""

    __slots__ = ("total",)

    def __init__(self, total: float):
        self.total = total

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Odometry):
            return NotImplemented
        return self.total == other.total

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Odometry(total={self.total:.3f})"


class OdometrySensor(Sensor):
    """Odometry: the world's total path length (m).

    The reading is the running total rather than a per-iteration difference, so it
    does not matter how often it is read (an antibody that ``needs`` it would read it
    every physics step). The distance travelled over an iteration is the difference of
    two readings: the detector keeps the previous iteration's total; the reinforcer
    subtracts ``before`` from ``after``.
    """

    requires = (Odometer,)

    def __init__(self):
        self._checked = None

    def read(self, world: Any) -> Odometry:
        if self._checked is not world:
            require_protocol(world, Odometer, self.name)
            self._checked = world
        return Odometry(float(world.odometer))
