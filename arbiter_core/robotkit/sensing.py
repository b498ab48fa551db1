"""What robot sensor models share: the offset and protocol checks, the reuse-while-still cache.

Each sensor (a robot plugin's laser and sonar, :mod:`.camera`, :mod:`.odometry`) talks
to the world only through the core protocols of :mod:`arbiter_core.protocols`
(``RangeScanner``, ``SonarRays``, ``MarkerCamera``, ``Odometer``) and returns a small
slotted reading object. Readings cache the metrics derived from them (Z_min, Z_av,
R_min, Z_max, E_av, ...) so that the detector, the antibodies and the reinforcer compute
each at most once per reading.

Bearings follow the core convention: robot frame, 0 straight ahead, positive
counter-clockwise (to the robot's left), radians.
"""
from __future__ import annotations

import math
from typing import Any

from ..errors import ArbiterInputError
from ..protocols import Simulation
from ..validation import check_number


DEG = math.pi / 180.0


def check_offset(name: str, value: Any) -> tuple[float, float]:
    try:
        x, y = value
        return (check_number(name, x), check_number(name, y))
    except (TypeError, ValueError):
        raise ArbiterInputError(f"{name}: expected an (x, y) pair in metres, got {value!r}") from None


def require_protocol(world: Any, protocol: type, sensor: str) -> None:
    if not isinstance(world, protocol):
        raise ArbiterInputError(
            f"sensor {sensor!r}: the world {type(world).__name__} does not implement {protocol.__name__}")


class StillMemo:
    """Reuse of a sensor's last world query while the robot stands still.

    In a :class:`~arbiter_core.protocols.Simulation` the geometry changes only when a door
    closes behind the robot, so what a sensor sees is a function of the robot's pose and
    the number of doors crossed. While both stay the same (a stalled robot: a blocked
    step leaves the pose exactly as it was) the last query's answer is reused; noise is
    still drawn afresh. Worlds that are not Simulations (robot adapters, fakes) are always
    queried. ``reuse_when_still=False`` turns it off.
    """

    __slots__ = ("enabled", "world", "key", "value")

    def __init__(self, enabled: bool):
        self.enabled = bool(enabled)
        self.world = None
        self.key = None
        self.value = None

    def bind(self, world: Any) -> None:
        self.world = world if self.enabled and isinstance(world, Simulation) else None
        self.key = self.value = None

    def clear(self) -> None:
        self.key = self.value = None

    def lookup(self, world: Any) -> tuple[Any, Any]:
        """(key, cached value or None) for the world's current state."""
        if world is not self.world:
            return None, None
        key = (world.pose, world.doors_crossed)
        return key, (self.value if key == self.key else None)

    def store(self, key: Any, value: Any) -> None:
        if key is not None:
            self.key, self.value = key, value
