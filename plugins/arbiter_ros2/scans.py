"""A recorded ``sensor_msgs/msg/LaserScan`` as a laser model reads it, on ROS conventions.

Angles. Beam i is at ``angle_min + i * angle_increment`` in the scan's frame, counter-
clockwise about its z; the increment may be negative (a driver in chronological order) and
the angles are taken modulo 2 pi, so any beam count and field of view, [0, 2 pi) or
[-pi, pi), is one circle of bearings. ``angle_max`` is not trusted (drivers disagree on
whether it is the last beam). The frame's :class:`~.frames.Mount` turns the beams into
``base_link`` bearings.

Ranges (REP 117). A finite range in [``range_min``, ``range_max``] is a return; ``+inf``
is no return, read as the scan's ``range_max`` (as far as the laser saw free; the model's
maximum range if that is shorter); ``-inf`` is an object nearer than
``range_min``, read as ``range_min``; ``nan``, and any finite value outside the message's
limits (a driver's 0), is no measurement: the beam takes the value of the nearest beam that
has one, and a scan with none is invalid. None of them becomes open space by accident.

Resampling. Each of the model's bearings reads the beam nearest to it, which must lie
within half an increment (plus a hair): a model bearing the scan does not cover is an error
naming both fields of view. Where the laser's mount (from TF) is not the model's, the
returns are moved to the model's origin first (each beam's end point, or its ray to
``range_max`` when it has no return, seen from the model's mount).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arbiter_core.errors import ArbiterInputError

from .frames import Mount

TWO_PI = 2.0 * math.pi
#: Slack on "within half an increment" (rad), for rounding in float32 angles.
ANGLE_SLACK = 1e-6


@dataclass(frozen=True)
class LaserModel:
    """What a laser sensor model asks of a scan: its base-frame ``bearings`` (rad), its
    mount ``offset`` (m) and ``max_range`` (m)."""

    bearings: np.ndarray
    offset: tuple[float, float]
    max_range: float

    def field(self) -> str:
        deg = np.degrees(self.bearings)
        return (f"{len(deg)} beams over [{deg.min():.2f}, {deg.max():.2f}] deg"
                if len(deg) > 1 else f"1 beam at {deg[0]:.2f} deg")


@dataclass
class ScanCodes:
    """How many beams of the scans read so far were each REP 117 case."""

    no_return: int = 0
    too_close: int = 0
    invalid: int = 0
    invalid_scans: int = 0


def clean_ranges(msg: object, max_range: float, codes: ScanCodes) -> np.ndarray | None:
    """The scan's ranges with REP 117 resolved (module docstring); None when no beam has a
    measurement. A signalling NaN (a float32 pattern no driver writes, but damaged data
    holds) is a NaN like any other, read without numpy's cast warning."""
    with np.errstate(invalid="ignore"):
        r = np.asarray(msg.ranges, dtype=float)
    lo, hi = float(msg.range_min), float(msg.range_max)
    no_return = np.isposinf(r)
    too_close = np.isneginf(r)
    measured = np.isfinite(r) & (r >= lo) & (r <= hi)
    invalid = ~(measured | no_return | too_close)
    codes.no_return += int(no_return.sum())
    codes.too_close += int(too_close.sum())
    codes.invalid += int(invalid.sum())
    out = np.where(no_return, min(hi, max_range), np.where(too_close, lo, r))
    if invalid.all():
        codes.invalid_scans += 1
        return None
    if invalid.any():
        out[invalid] = out[nearest_measured(~invalid)[invalid]]
    return out


def nearest_measured(ok: np.ndarray) -> np.ndarray:
    """For every beam, the index of the nearest beam with a measurement around the circle
    of indices (the lower one on ties)."""
    n, k = len(ok), np.flatnonzero(ok)
    ring = np.concatenate([k - n, k, k + n])
    idx = np.arange(n)
    pos = np.clip(np.searchsorted(ring, idx), 1, len(ring) - 1)
    lo, hi = ring[pos - 1], ring[pos]
    return np.where(idx - lo <= hi - idx, lo, hi) % n


def beam_angles(msg: object) -> tuple[np.ndarray, float]:
    """The scan-frame angle of every beam (rad) and the increment's size."""
    n = len(msg.ranges)
    inc = float(msg.angle_increment)
    return float(msg.angle_min) + inc * np.arange(n), abs(inc)


def covered(beams: np.ndarray, step: float, model: np.ndarray) -> np.ndarray:
    """(nearest beam index, whether within half a step) for each model bearing, on the circle."""
    diff = np.abs((model[:, None] - beams[None, :] + math.pi) % TWO_PI - math.pi)
    k = diff.argmin(axis=1)
    return k, diff[np.arange(len(model)), k] <= step / 2 + ANGLE_SLACK


def scan_field(beams: np.ndarray, step: float) -> str:
    """The scan's field in words, for an error: its beam count, its extent and spacing."""
    deg = np.degrees(np.sort(beams))
    gaps = np.diff(np.concatenate([deg, [deg[0] + 360.0]]))
    if len(deg) > 1 and gaps.max() <= math.degrees(step) * 1.5:
        return f"{len(deg)} beams all around (every {math.degrees(step):.2f} deg)"
    start = deg[(int(gaps.argmax()) + 1) % len(deg)]
    span = 360.0 - gaps.max() if len(deg) > 1 else 0.0
    return (f"{len(deg)} beams over [{start:.2f}, {start + span:.2f}] deg "
            f"(every {math.degrees(step):.2f} deg)")


class ScanReader:
    """Reads scans for one laser model (module docstring): :meth:`read` gives the model's
    ranges, or None for a scan with no measurement."""

    def __init__(self, model: LaserModel, mount: Mount, resample: bool = True):
        self.model, self.mount, self.resample = model, mount, resample
        self.codes = ScanCodes()
        self._layout: tuple | None = None
        self.moved = math.dist(mount.origin, model.offset) > 1e-9

    def _index(self, msg: object, where: str) -> np.ndarray:
        """Which beam each model bearing reads, checked once per scan layout."""
        n = len(msg.ranges)
        layout = (n, float(msg.angle_min), float(msg.angle_increment))
        if self._layout is not None and self._layout[0] == layout:
            return self._layout[1]
        angles, step = beam_angles(msg)
        if n == 0 or (n > 1 and step == 0.0):
            raise ArbiterInputError(f"{where}: a scan of {n} beams with angle_increment {step:g}: no field of view")
        beams = self.mount.bearings(angles)
        k, ok = covered(beams, step if n > 1 else ANGLE_SLACK, self.model.bearings)
        exact = n == len(self.model.bearings) and np.allclose(beams[k], self.model.bearings, atol=1e-6)
        got = f"{where}: the scan has {scan_field(beams, step)} in base_link"
        if not ok.all():
            raise ArbiterInputError(f"{got}, which does not cover the field of view of the laser model "
                                    f"({self.model.field()})")
        if not exact and not self.resample:
            raise ArbiterInputError(f"{got}, the laser model has {self.model.field()}; resampling is off")
        self._layout = (layout, k, beams)
        return k

    def read(self, msg: object, where: str) -> np.ndarray | None:
        k = self._index(msg, where)
        r = clean_ranges(msg, self.model.max_range, self.codes)
        if r is None:
            return None
        if self.moved:
            return self._from_model_origin(r)
        return np.minimum(r[k], self.model.max_range)

    def _from_model_origin(self, r: np.ndarray) -> np.ndarray:
        """The ranges seen from the model's mount: each beam's end point re-bearinged."""
        beams = self._layout[2]
        px = self.mount.x + r * np.cos(beams) - self.model.offset[0]
        py = self.mount.y + r * np.sin(beams) - self.model.offset[1]
        b, d = np.arctan2(py, px), np.hypot(px, py)
        diff = np.abs((self.model.bearings[:, None] - b[None, :] + math.pi) % TWO_PI - math.pi)
        return np.minimum(d[diff.argmin(axis=1)], self.model.max_range)


def range_value(msg: object, low: float, high: float) -> float | None:
    """A ``sensor_msgs/msg/Range`` reading on REP 117: +inf no echo (``high``), -inf nearer
    than its minimum (``low``), finite values clipped; None for nan (no measurement)."""
    r = float(msg.range)
    if math.isnan(r):
        return None
    if r == math.inf:
        return high
    if r == -math.inf:
        return low
    return min(max(r, low), high)
