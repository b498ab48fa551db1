"""The LDS-01, the Burger's 360 degree laser: the LdsScan reading and the LdsSensor.

One sensor plays both parts that the paper's robot splits between its front laser and its
rear sonar ring. The half ahead (bearings -90 to +90 degrees, 181 beams) is a Table 1 laser
scan, whose Z_min, R_min, Z_av and Z_max the detector and the antibodies read as they read
the paper's robot's. The rear arc gives E_av for "blocked behind": the mean of eight rear
readings, each the nearest beam within 15 degrees of one of the bearings of the paper robot's
rear sonar ring (+-90, +-130, +-150, +-170 degrees: Stage's p3dx sonar, each cone 30
degrees), so that E_av means what it means there (a reading, docs/assumptions.md).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from arbiter_core import Sensor
from arbiter_core.protocols import RangeScanner
from arbiter_core.robotkit.laser import LaserGeometry, LaserScan
from arbiter_core.robotkit.sensing import StillMemo, check_offset, require_protocol
from arbiter_core.validation import check_number

from . import spec


#: The rear readings' bearings (deg) and the cone each takes its nearest beam from (deg).
REAR_BEARINGS = (-90.0, -130.0, -150.0, -170.0, 170.0, 150.0, 130.0, 90.0)
REAR_CONE = 30.0


def front_and_rear(bearings: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """Indices of the beams ahead (|bearing| <= 90 degrees, ordered right to left), and for
    each rear reading the indices of the beams in its cone, for bearings in [0, 2 pi)."""
    signed = np.round(np.degrees(np.angle(np.exp(1j * np.asarray(bearings, dtype=float)))), 9)
    ahead = np.flatnonzero(np.abs(signed) <= 90.0)
    ahead = ahead[np.argsort(signed[ahead], kind="stable")]
    rear = [np.flatnonzero(np.abs((signed - c + 180.0) % 360.0 - 180.0) <= REAR_CONE / 2 + 1e-9)
            for c in REAR_BEARINGS]
    return ahead, rear


class LdsScan(LaserScan):
    """One LDS-01 scan: the half ahead as a :class:`LaserScan` (its ``ranges`` and metrics),
    ``rear`` (the eight rear readings, m) and E_av; :meth:`as_array` is all 360 ranges in the
    sensor's order (0, 1, ..., 359 degrees)."""

    __slots__ = ("rear", "all_ranges", "_eav")

    def __init__(self, all_ranges: np.ndarray, geometry: LaserGeometry, ahead: np.ndarray,
                 rear: list[np.ndarray]):
        super().__init__(all_ranges[ahead], geometry)
        self.all_ranges = all_ranges
        self.rear = np.array([all_ranges[k].min() for k in rear])
        self._eav = None

    @property
    def e_av(self) -> float:
        """E_av: the mean of the eight rear readings (m); a cone without return reads the maximum range."""
        if self._eav is None:
            self._eav = float(self.rear.mean())
        return self._eav

    def as_array(self) -> np.ndarray:
        """The 360 ranges (m), in the sensor's beam order (not a copy: do not modify)."""
        return self.all_ranges

    def __repr__(self) -> str:
        return f"LdsScan(z_min={self.z_min:.3f}, z_av={self.z_av:.3f}, e_av={self.e_av:.3f})"


class LdsSensor(Sensor):
    """The LDS-01: 360 beams at 1 degree over [0, 2 pi), 0.12-3.5 m, mounted at (-0.032, 0).

    Parameters: ``range_min`` (0.12 m) and ``max_range`` (3.5 m): a ray that hits nothing
    within ``max_range`` reads ``max_range``, and a surface nearer than ``range_min`` reads
    ``range_min`` (the sensor cannot tell how near; it is an object, not open space);
    ``noise`` (True): Gaussian range noise of the published precision, sigma 10 mm below
    0.5 m and 3.5 % of the range from there, ``noise_scale`` times that (1; 0 turns it off),
    never on a ray without return; ``offset`` (the mount on ``base_link``, (-0.032, 0));
    ``reuse_when_still`` (True: in a Simulation, reuse the last exact scan while the pose
    and the doors crossed are unchanged; noise is still drawn afresh).
    """

    name = "lds-01"
    requires = (RangeScanner,)
    #: Its frame on the robot (the URDF's link), for the ROS 2 messages written of it.
    frame = spec.LDS_FRAME

    def __init__(self, range_min: float = spec.LDS_RANGE_MIN, max_range: float = spec.LDS_RANGE_MAX,
                 noise_scale: float = 1.0, offset: Sequence[float] = spec.LDS_MOUNT,
                 reuse_when_still: bool = True):
        self.max_range = check_number("max_range", max_range, low=0.0, strict_low=True)
        self.range_min = check_number("range_min", range_min, low=0.0, high=self.max_range)
        self.noise_scale = check_number("noise_scale", noise_scale, low=0.0)
        self.offset = check_offset("offset", offset)
        self.samples = spec.LDS_BEAMS
        self.fov = 360.0
        self.bearings = np.array(spec.lds_bearings())
        self.bearings.setflags(write=False)
        self._ahead, self._rear = front_and_rear(self.bearings)
        signed = np.angle(np.exp(1j * self.bearings[self._ahead]))        # -pi/2 .. pi/2, right to left
        self.geometry = LaserGeometry(np.round(signed, 15), self.max_range)
        self._memo = StillMemo(reuse_when_still)
        self._checked = None
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._checked = None

    def array_bounds(self) -> tuple[float, float]:
        """(low, high) of :meth:`LdsScan.as_array`."""
        return self.range_min, self.max_range

    def sigma(self, r: np.ndarray) -> np.ndarray:
        """The noise's standard deviation at ranges ``r`` (m)."""
        far = np.asarray(r, dtype=float) >= spec.LDS_PRECISION_SPLIT
        return self.noise_scale * np.where(far, spec.LDS_PRECISION_FAR * r, spec.LDS_PRECISION_NEAR)

    def read(self, world: Any) -> LdsScan:
        if self._checked is not world:
            require_protocol(world, RangeScanner, self.name)
            self._checked = world
            self._memo.bind(world)
        key, r = self._memo.lookup(world)
        if r is None:
            r = np.array(world.range_scan(self.bearings, self.max_range, offset=self.offset), dtype=float)
            r.setflags(write=False)
            self._memo.store(key, r)
        out = np.array(r, dtype=float)
        if self.noise_scale > 0:
            hit = out < self.max_range
            out[hit] += self._rng.normal(0.0, 1.0, int(hit.sum())) * self.sigma(out[hit])
        np.clip(out, self.range_min, self.max_range, out=out)
        return LdsScan(out, self.geometry, self._ahead, self._rear)
