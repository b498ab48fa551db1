"""Checks of constructor parameters and readings, shared by every plugin.

Each raises :class:`~arbiter_core.errors.ArbiterInputError` naming the argument and
what was expected, so a bad value in a YAML experiment surfaces as a one-line error.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import ArbiterInputError


def check_number(name: str, value: Any, *, low: float | None = None, high: float | None = None,
                 strict_low: bool = False) -> float:
    """``value`` as a finite float within [low, high] (or (low, high] with ``strict_low``)."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ArbiterInputError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(out):
        raise ArbiterInputError(f"{name}: expected a finite number, got {value!r}")
    if low is not None and (out <= low if strict_low else out < low):
        raise ArbiterInputError(f"{name}: expected a number {'>' if strict_low else '>='} {low:g}, got {value!r}")
    if high is not None and out > high:
        raise ArbiterInputError(f"{name}: expected a number <= {high:g}, got {value!r}")
    return out


def check_count(name: str, value: Any, low: int = 1) -> int:
    """``value`` as an int >= ``low`` (booleans are not counts)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ArbiterInputError(f"{name}: expected an integer >= {low}, got {value!r}")
    return int(value)


def check_flag(name: str, value: Any) -> bool:
    """``value`` as a bool; only true or false (not 0, 1 or a string) is a flag."""
    if not isinstance(value, (bool, np.bool_)):
        raise ArbiterInputError(f"{name}: expected true or false, got {value!r}")
    return bool(value)


def check_choice(name: str, value: Any, choices: Sequence[str]) -> str:
    """``value`` if it is one of the strings ``choices``, else a one-line error listing them."""
    if not isinstance(value, str) or value not in choices:
        raise ArbiterInputError(f"{name}: expected one of {', '.join(choices)}, got {value!r}")
    return value


def require_reading(readings: Mapping[str, Any], name: str, component: str) -> Any:
    """The reading of sensor ``name``, or an error saying which ``component`` needed it."""
    try:
        return readings[name]
    except KeyError:
        raise ArbiterInputError(
            f"{component}: no reading of sensor {name!r}; got {sorted(readings)}") from None
