"""A laser's readings: its geometry and 30 degree sectors (Table 1), and the LaserScan reading.

A robot plugin's laser sensor (``requires`` :class:`~arbiter_core.protocols.RangeScanner`)
returns a :class:`LaserScan` over the bearings of its :class:`LaserGeometry`; the Table 1
detector, the Table 2 antibodies and the RL rules read Z_min, Z_av, R_min and Z_max from it.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import ArbiterInputError


class LaserGeometry:
    """What a laser's readings share: bearings, their 30 degree sectors, tie-break order."""

    __slots__ = ("bearings", "sectors", "n", "max_range", "ahead_first", "n_sectors")

    def __init__(self, bearings: np.ndarray, max_range: float, n_sectors: int = 6,
                 left_first: bool = True):
        b = np.ascontiguousarray(bearings, dtype=float)
        b.setflags(write=False)
        self.bearings = b
        self.n = len(b)
        self.max_range = float(max_range)
        self.ahead_first = np.argsort(np.abs(np.round(b, 12)), kind="stable")   # ties: the right one first
        self.n_sectors = n_sectors
        self.sectors = sector_indices(b, n_sectors, left_first)


def sector_indices(bearings: np.ndarray, n_sectors: int = 6, left_first: bool = True) -> np.ndarray:
    """Sector number 1..n_sectors of each bearing (rad) over the 180 degrees ahead.

    With the paper's six sectors and ``left_first``: 1 = [+60, +90], 2 = [+30, +60),
    3 = [0, +30), 4 = (-30, 0), 5 = (-60, -30], 6 = [-90, -60] (degrees, positive to
    the left). The side sectors are closed at +-30 and +-60 degrees towards the side so
    that the partition is mirror-symmetric and matches Table 1 (centre = -29..29 at
    whole degrees); 0 degrees goes to sector 3. ``left_first=False`` numbers from the
    right instead (1 = [-90, -60], ..., 6 = [+60, +90]).
    """
    if n_sectors < 2 or n_sectors % 2:
        raise ArbiterInputError(f"n_sectors: expected an even number >= 2, got {n_sectors}")
    width = 180.0 / n_sectors
    deg = np.degrees(np.asarray(bearings, dtype=float))
    deg = np.round(deg, 9)                       # whole-degree bearings land on the boundaries exactly
    half = n_sectors // 2
    mag = np.clip(np.floor(np.abs(deg) / width), 0, half - 1).astype(int)   # 0 = nearest ahead
    left = deg >= 0
    # left side: nearest-ahead sector is `half`, outermost is 1
    out = np.where(left, half - mag, half + 1 + mag)
    if not left_first:
        out = n_sectors + 1 - out
    return out.astype(np.int64)


class LaserScan:
    """One laser scan: ``ranges`` (m) at ``geometry.bearings``, metrics cached on demand."""

    __slots__ = ("ranges", "geometry", "_zmin", "_zav", "_imin", "_zmax", "_imax")

    def __init__(self, ranges: np.ndarray, geometry: LaserGeometry):
        self.ranges = ranges
        self.geometry = geometry
        self._zmin = None
        self._zav = None
        self._imin = -1
        self._zmax = None
        self._imax = -1

    @classmethod
    def synthetic(cls, ranges: Sequence[float] | np.ndarray, *, fov: float = 180.0,
                  max_range: float = 8.0) -> "LaserScan":
        """A scan from given ranges, evenly spread over ``fov`` degrees (right to left)."""
        r = np.asarray(ranges, dtype=float)
        half = math.radians(fov) / 2
        b = np.linspace(-half, half, len(r)) if len(r) > 1 else np.zeros(1)
        return cls(r, LaserGeometry(b, max_range))

    def _compute(self) -> None:
        r = self.ranges
        i = int(r.argmin())
        self._imin = i
        self._zmin = float(r[i])
        self._zav = float(r.sum()) / self.geometry.n

    @property
    def z_min(self) -> float:
        """Z_min: the smallest range (m)."""
        if self._zmin is None:
            self._compute()
        return self._zmin

    @property
    def z_av(self) -> float:
        """Z_av: the mean of all ranges (m); a ray without return counts as the maximum range."""
        if self._zav is None:
            self._compute()
        return self._zav

    @property
    def z_min_index(self) -> int:
        if self._zmin is None:
            self._compute()
        return self._imin

    @property
    def z_min_bearing(self) -> float:
        """Bearing (rad) of Z_min (the first, i.e. rightmost, sample on ties)."""
        return float(self.geometry.bearings[self.z_min_index])

    @property
    def r_min(self) -> int:
        """R_min: the sector (1..6) of Z_min; see :func:`sector_indices`."""
        return int(self.geometry.sectors[self.z_min_index])

    def _compute_max(self) -> None:
        # the first maximum in order of increasing |bearing|: among equal maxima (rays that
        # hit nothing all read max_range) the one nearest straight ahead
        order = self.geometry.ahead_first
        i = int(order[self.ranges[order].argmax()])
        self._zmax, self._imax = float(self.ranges[i]), i

    @property
    def z_max(self) -> float:
        """Z_max: the largest range (m)."""
        if self._zmax is None:
            self._compute_max()
        return self._zmax

    @property
    def z_max_bearing(self) -> float:
        """Bearing (rad) of Z_max; among equal maxima the one nearest straight ahead."""
        if self._zmax is None:
            self._compute_max()
        return float(self.geometry.bearings[self._imax])

    def as_array(self) -> np.ndarray:
        """The ranges (m), one per sample, right to left (not a copy: do not modify)."""
        return self.ranges

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LaserScan):
            return NotImplemented
        return bool(np.array_equal(self.ranges, other.ranges)
                    and np.array_equal(self.geometry.bearings, other.geometry.bearings))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"LaserScan(n={len(self.ranges)}, z_min={self.z_min:.3f}, z_av={self.z_av:.3f})"
