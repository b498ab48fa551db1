"""The one strict validator: checks of parameters, indices and readings, for every layer.

The YAML schema (:mod:`arbiter_core.experiments.schema`), the constructors behind
:func:`arbiter_core.create`, the immune maths and the command line's number arguments
all check values with these. Strict means: a bool is not a number (``True`` is not 1),
a string is not a number (``"0.5"`` is not 0.5), and a flag is a real bool (``"no"`` is
not false). Each failure is an :class:`~arbiter_core.errors.ArbiterInputError` naming
the parameter and what was expected, so it surfaces as one line.
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError


def kind_of(value: Any) -> str:
    """What ``value`` is, for a message: ``a string``, ``an empty mapping``, ``null``, ..."""
    if value is None:
        return "null"
    if isinstance(value, (str, list, dict)) and not value:
        return {str: "an empty string", list: "an empty list", dict: "an empty mapping"}[type(value)]
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "a list", dict: "a mapping"}.get(type(value), type(value).__name__)


def is_number(value: Any) -> bool:
    """Whether ``value`` is a real number: an int, float or numpy number, not a bool or a string."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def is_finite_number(value: Any) -> bool:
    """Whether ``value`` is a real number (:func:`is_number`) that is neither NaN nor infinite."""
    return is_number(value) and math.isfinite(value)


def is_integer(value: Any) -> bool:
    """Whether ``value`` is an integer (a Python or numpy int), not a bool, a float or a string."""
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def check_number(name: str, value: Any, *, low: float | None = None, high: float | None = None,
                 strict_low: bool = False) -> float:
    """``value`` as a finite float within [low, high] (or (low, high] with ``strict_low``)."""
    if not is_number(value):
        raise ArbiterInputError(f"{name}: expected a finite number, got {kind_of(value)} {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ArbiterInputError(f"{name}: expected a finite number, got {value!r}")
    if low is not None and (out <= low if strict_low else out < low):
        raise ArbiterInputError(f"{name}: expected a number {'>' if strict_low else '>='} {low:g}, got {value!r}")
    if high is not None and out > high:
        raise ArbiterInputError(f"{name}: expected a number <= {high:g}, got {value!r}")
    return out


def check_integer(name: str, value: Any, *, low: int | None = None) -> int:
    """``value`` as an int (booleans, floats and strings are not integers), >= ``low`` if given."""
    if not is_integer(value):
        raise ArbiterInputError(f"{name}: expected an integer, got {kind_of(value)} {value!r}")
    if low is not None and value < low:
        raise ArbiterInputError(f"{name}: expected an integer >= {low}, got {value!r}")
    return int(value)


def check_count(name: str, value: Any, low: int = 1) -> int:
    """``value`` as an int >= ``low`` (1 by default): a count of things."""
    return check_integer(name, value, low=low)


def check_index(name: str, value: Any, size: int, what: str = "index") -> int:
    """``value`` as an index in 0..size-1 (an integer, not a bool)."""
    if not is_integer(value) or not 0 <= value < size:
        raise ArbiterInputError(f"{name}: {what} {value!r} out of range, expected 0..{size - 1}")
    return int(value)


def check_flag(name: str, value: Any) -> bool:
    """``value`` as a bool; only true or false (not 0, 1 or a string) is a flag."""
    if not isinstance(value, (bool, np.bool_)):
        raise ArbiterInputError(f"{name}: expected true or false, got {kind_of(value)} {value!r}")
    return bool(value)


def check_choice(name: str, value: Any, choices: Sequence[str]) -> str:
    """``value`` if it is one of the strings ``choices``, else a one-line error listing them."""
    if not isinstance(value, str) or value not in choices:
        raise ArbiterInputError(f"{name}: expected one of {', '.join(choices)}, got {value!r}")
    return value


def check_antigen_indices(name: str, value: Any, *, allow_empty: bool = True) -> frozenset[int]:
    """A list of antigen indices (integers >= 0), such as an arbiter's ``stall_antigens``."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, set, frozenset, np.ndarray)) \
            or (not allow_empty and len(value) == 0):
        qualifier = "non-empty " if not allow_empty else ""
        raise ArbiterInputError(f"{name}: expected a {qualifier}list of antigen indices, got {value!r}")
    out = []
    for k, j in enumerate(value):
        if not is_integer(j) or j < 0:
            raise ArbiterInputError(f"{name}[{k}]: expected an antigen index (integer >= 0), got {j!r}")
        out.append(int(j))
    return frozenset(out)


def check_indices(name: str, value: Any, what: str = "antibody") -> frozenset[int]:
    """A collection of ``what`` indices (integers >= 0), e.g. a reinforcer's reverse antibodies."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        raise ArbiterInputError(f"{name}: expected a list of {what} indices, got {value!r}")
    items = list(value)
    for k, j in enumerate(items):
        if not is_integer(j) or j < 0:
            raise ArbiterInputError(f"{name}[{k}]: expected {what} index (integer >= 0), got {j!r}")
    return frozenset(int(j) for j in items)


def require_reading(readings: Mapping[str, Any], name: str, component: str) -> Any:
    """The reading of sensor ``name``, or an error saying which ``component`` needed it."""
    try:
        return readings[name]
    except KeyError:
        raise ArbiterInputError(
            f"{component}: no reading of sensor {name!r}; got {sorted(readings)}") from None
