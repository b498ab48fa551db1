"""Registering a robot: its components and its :class:`~arbiter_core.RobotSpec`, in one call."""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from ..interfaces import RobotSpec


def register_robot(register: Any, spec: RobotSpec, *, sensors: Iterable[type], detector: type,
                   antibodies: Iterable[type], reinforcer: type) -> None:
    """Add a robot's sensor, detector, antibody and reinforcer classes and its spec to
    ``register`` (what an ``arbiter_register`` hook receives)."""
    for cls in sensors:
        register.add_sensor(cls)
    register.add_detector(detector)
    for cls in antibodies:
        register.add_antibody(cls)
    register.add_reinforcer(reinforcer)
    register.add_robot(spec)
