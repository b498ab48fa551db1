"""Resolving the components a check drives (names, classes, instances), their robot and sensors,
and calling them so that a crash on valid input becomes an AssertionError.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np

from ..errors import ArbiterInputError
from ..interfaces import RobotSpec, Sensor


def call_checked(label: str, what: str, fn: Callable[..., Any], *args: Any) -> Any:
    """Call a component's method; an exception it raises becomes an AssertionError saying so."""
    try:
        return fn(*args)
    except AssertionError:
        raise
    except Exception as exc:  # noqa: BLE001 - any crash on valid input is a violation
        raise AssertionError(f"{label}: {what} raised {type(exc).__name__}: {exc}") from exc


def registry_or_default(registry):
    if registry is not None:
        return registry
    from ..registry import get_registry
    return get_registry()


def resolve_component(kind: str, target: Any, base: type, registry, params: Mapping[str, Any] | None):
    """(instance, factory or None, label) for a registered name, a class or an instance."""
    params = dict(params or {})
    if isinstance(target, str):
        reg = registry_or_default(registry)
        reg.get(kind, target)  # UnknownComponentError with a did-you-mean
        factory = lambda: reg.create(kind, target, **params)  # noqa: E731
        label = f"{kind} {target!r}"
    elif isinstance(target, type):
        assert issubclass(target, base), f"{target.__name__} is not a subclass of {base.__name__}"
        factory = lambda: target(**params)  # noqa: E731
        label = f"{kind} {getattr(target, 'name', '') or target.__name__!r}"
    else:
        if params:
            raise ArbiterInputError(f"params: given an instance of {type(target).__name__}, params cannot apply")
        factory = None
        label = f"{kind} {getattr(target, 'name', '') or type(target).__name__!r}"
    obj = factory() if factory is not None else target
    assert isinstance(obj, base), f"{label}: {type(obj).__name__} is not a {base.__name__}"
    name = getattr(type(obj), "name", "")
    assert isinstance(name, str) and name, f"{label}: the class-level `name` must be a non-empty string, got {name!r}"
    return obj, factory, label


def robot_spec(robot, registry) -> RobotSpec | None:
    if robot is None or isinstance(robot, RobotSpec):
        return robot
    return registry_or_default(registry).get("robot", robot)


def make_sensors(sensors, robot: RobotSpec | None, fallback: Iterable[str], registry) -> dict[str, Sensor]:
    """Sensor instances by name, from ``sensors``, the robot's sensors, or ``fallback`` names."""
    if sensors is None:
        names = list(robot.sensors) if robot is not None else list(fallback)
        sensors = {n: n for n in names}
    elif not isinstance(sensors, Mapping):
        items = {}
        for s in sensors:
            key = s if isinstance(s, str) else getattr(s, "name", "")
            items[key] = s
        sensors = items
    out: dict[str, Sensor] = {}
    for key, s in sensors.items():
        if isinstance(s, str):
            s = registry_or_default(registry).create("sensor", s)
        elif isinstance(s, type):
            s = s()
        assert isinstance(s, Sensor), f"sensor {key!r}: {type(s).__name__} is not a Sensor"
        out[key] = s
    return out


def check_world(world, sensors: Mapping[str, Sensor], label: str) -> None:
    for key, s in sensors.items():
        for proto in getattr(type(s), "requires", ()):
            assert isinstance(world, proto), (
                f"{label}: the world {type(world).__name__} does not implement {proto.__name__}, "
                f"which sensor {key!r} requires")


def read_all(sensors: Mapping[str, Sensor], world) -> dict[str, Any]:
    return {k: call_checked(f"sensor {k!r}", "read()", s.read, world) for k, s in sensors.items()}


def reset_sensors(sensors: Mapping[str, Sensor], seed: int) -> None:
    rng = np.random.default_rng(seed)
    for k, s in sensors.items():
        call_checked(f"sensor {k!r}", "reset()", s.reset, rng)
