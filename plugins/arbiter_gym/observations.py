"""Sensor readings as arrays, and the observation space they span.

The Gymnasium environment never imports a robot plugin: it turns each sensor's
reading into a float32 vector generically, trying in order

1. the conversion hook: ``reading.as_array()`` (any array-like of numbers), with
   bounds from ``sensor.array_bounds()`` (a ``(low, high)`` pair of scalars or
   arrays shaped like the vector) when the sensor offers it;
2. a range scan: a reading with a ``ranges`` array (laser, sonar), bounded by the
   sensor's ``min_range`` (0 if it has none) and ``max_range``;
3. a blob view: a reading with ``seen`` (bool) and ``primary`` (the tracked blob or
   None, with ``bearing`` in radians and ``area`` or ``size``), as
   ``[seen, bearing, size]`` (zeros when nothing is seen); bearing within
   [-pi, pi], size within [0, width * height] when the sensor has ``width`` and
   ``height``;
4. a number or an array-like of numbers, used as it is.

Bounds that none of these provide are the largest finite float32 values. A reading
matching none of them (e.g. the Pioneer's odometer total, which grows without bound)
is left out of the observation unless asked for by name, which is then an error.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np

from arbiter_core import ArbiterInputError

F32_MAX = float(np.finfo(np.float32).max)


@dataclass(frozen=True)
class ReadingAdapter:
    """How one sensor's reading becomes a float32 vector, and that vector's bounds."""

    name: str
    kind: str                                   # "as_array", "ranges", "blob" or "numeric"
    convert: Callable[[Any], np.ndarray]
    low: np.ndarray
    high: np.ndarray

    @property
    def shape(self) -> tuple[int, ...]:
        return self.low.shape

    def __call__(self, reading: Any) -> np.ndarray:
        arr = np.asarray(self.convert(reading), dtype=np.float32).reshape(self.low.shape)
        # keep every value inside the declared box (noise, or a NaN from a broken driver)
        arr = np.nan_to_num(arr, nan=0.0, posinf=F32_MAX, neginf=-F32_MAX)
        return np.clip(arr, self.low, self.high)


def _numeric(value: Any) -> np.ndarray | None:
    if isinstance(value, Real):                 # a bool too: it reads as 0 or 1
        return np.array([float(value)])
    if isinstance(value, (np.ndarray, list, tuple)):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            return None
        return arr.ravel() if arr.size else None
    return None


def _bounds(shape: tuple[int, ...], low: Any, high: Any) -> tuple[np.ndarray, np.ndarray]:
    lo = np.broadcast_to(np.asarray(low, dtype=np.float32), shape).copy()
    hi = np.broadcast_to(np.asarray(high, dtype=np.float32), shape).copy()
    return lo, hi


def _range_bounds(sensor: Any) -> tuple[float, float]:
    hi = getattr(sensor, "max_range", None)
    lo = getattr(sensor, "min_range", 0.0)
    try:
        hi = float(hi) if hi is not None else F32_MAX
        lo = float(lo) if lo is not None else 0.0
    except (TypeError, ValueError):
        return 0.0, F32_MAX
    return (0.0 if lo > hi else lo), hi


def _blob_size(blob: Any) -> float:
    for attr in ("area", "size"):
        v = getattr(blob, attr, None)
        if v is not None:
            return float(v)
    return 0.0


def _blob_vector(view: Any) -> np.ndarray:
    primary = getattr(view, "primary", None)
    if not view.seen or primary is None:
        return np.zeros(3)
    return np.array([1.0, float(primary.bearing), _blob_size(primary)])


def adapter_for(name: str, sensor: Any, reading: Any) -> ReadingAdapter | None:
    """The adapter for ``sensor``'s ``reading``, or None if it has no array form."""
    if callable(getattr(reading, "as_array", None)):
        arr = np.asarray(reading.as_array(), dtype=float)
        shape = arr.shape
        bounds = getattr(sensor, "array_bounds", None)
        if callable(bounds):
            lo, hi = bounds()
        else:
            lo, hi = (_range_bounds(sensor) if hasattr(sensor, "max_range") else (-F32_MAX, F32_MAX))
        low, high = _bounds(shape, lo, hi)
        return ReadingAdapter(name, "as_array", lambda r: r.as_array(), low, high)
    ranges = getattr(reading, "ranges", None)
    if ranges is not None and _numeric(ranges) is not None:
        shape = np.asarray(ranges).shape
        low, high = _bounds(shape, *_range_bounds(sensor))
        return ReadingAdapter(name, "ranges", lambda r: r.ranges, low, high)
    if hasattr(reading, "seen") and hasattr(reading, "primary"):
        w, h = getattr(sensor, "width", None), getattr(sensor, "height", None)
        size_max = float(w) * float(h) if isinstance(w, Real) and isinstance(h, Real) else F32_MAX
        low = np.array([0.0, -math.pi, 0.0], dtype=np.float32)
        high = np.array([1.0, math.pi, size_max], dtype=np.float32)
        return ReadingAdapter(name, "blob", _blob_vector, low, high)
    arr = _numeric(reading)
    if arr is not None:
        low, high = _bounds(arr.shape, -F32_MAX, F32_MAX)
        return ReadingAdapter(name, "numeric", lambda r: np.ravel(np.asarray(r, dtype=float)), low, high)
    return None


def adapters(sensors: dict[str, Any], readings: dict[str, Any],
             wanted: list[str] | tuple[str, ...] | None = None) -> dict[str, ReadingAdapter]:
    """Adapters for the sensors named in ``wanted`` (default: every convertible one)."""
    names = list(sensors) if wanted is None else list(wanted)
    out: dict[str, ReadingAdapter] = {}
    for name in names:
        if name not in sensors:
            raise ArbiterInputError(f"sensors: unknown sensor {name!r}; the robot has {', '.join(sensors)}")
        if name == "antigens":
            raise ArbiterInputError("sensors: 'antigens' is reserved for the presenting-antigens key")
        ad = adapter_for(name, sensors[name], readings[name])
        if ad is None:
            if wanted is not None:
                raise ArbiterInputError(
                    f"sensors: the reading of sensor {name!r} ({type(readings[name]).__name__}) has no "
                    "array form (give it an as_array() method)")
            continue
        out[name] = ad
    return out
