"""The SICK LMS200 laser of the Pioneer: the LaserSensor (its readings: :mod:`arbiter_core.robotkit.laser`)."""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from arbiter_core import Sensor
from arbiter_core.protocols import RangeScanner
from arbiter_core.robotkit.laser import LaserGeometry, LaserScan, sector_indices
from arbiter_core.robotkit.sensing import StillMemo, check_offset, require_protocol
from arbiter_core.validation import check_count, check_number

from . import kernels

__all__ = ["LaserGeometry", "LaserScan", "LaserSensor", "sector_indices"]


class LaserSensor(Sensor):
    """SICK LMS200 laser: 181 samples over the 180 degrees ahead, 8 m, Gaussian noise.

    Parameters: ``fov`` (deg, 180), ``samples`` (181), ``max_range`` (m, 8.0), ``noise``
    (sigma of the Gaussian range noise, m, 0.01; 0 turns it off), ``offset`` (the
    laser's (x, y) on the robot, m, (0.15, 0): "a laser sensor at the front", the
    LMS200's scan centre 0.1 m behind the front of the 0.25 m disc), ``noise_on_max``
    (also perturb rays that hit nothing, default False: those read exactly
    ``max_range``, as the LMS200 reports no return), ``left_first`` (sector numbering,
    default True: sectors 1-2 are the left).
    Noisy ranges are clipped to [0, max_range]. ``reuse_when_still`` (True): in a
    Simulation, reuse the last exact scan while the pose and the doors crossed are
    unchanged (fresh noise is still added); see :class:`StillMemo`.
    """

    name = "laser"
    requires = (RangeScanner,)

    def __init__(self, fov: float = 180.0, samples: int = 181, max_range: float = 8.0,
                 noise: float = 0.01, offset: Sequence[float] = (0.15, 0.0),
                 noise_on_max: bool = False, left_first: bool = True, reuse_when_still: bool = True):
        self.fov = check_number("fov", fov, low=0.0, high=360.0, strict_low=True)
        self.samples = check_count("samples", samples, 1)
        self.max_range = check_number("max_range", max_range, low=0.0, strict_low=True)
        self.noise = check_number("noise", noise, low=0.0)
        self.offset = check_offset("offset", offset)
        self.noise_on_max = bool(noise_on_max)
        half = math.radians(self.fov) / 2
        bearings = np.linspace(-half, half, self.samples) if self.samples > 1 else np.zeros(1)
        self.geometry = LaserGeometry(bearings, self.max_range, 6, bool(left_first))
        self._memo = StillMemo(reuse_when_still)
        self._checked = None
        self.reset(np.random.default_rng(0))

    def array_bounds(self) -> tuple[float, float]:
        """(low, high) of :meth:`LaserScan.as_array`."""
        return 0.0, self.max_range

    #: Noise is drawn this many scans at a time (one generator call per block, not per scan).
    NOISE_BLOCK = 128

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._noise = None
        self._k = self.NOISE_BLOCK
        self._checked = None

    def _next_noise(self) -> np.ndarray:
        k = self._k
        if k >= self.NOISE_BLOCK:
            self._noise = self._rng.normal(0.0, self.noise, (self.NOISE_BLOCK, self.geometry.n))
            k = 0
        self._k = k + 1
        return self._noise[k]

    def read(self, world: Any) -> LaserScan:
        if self._checked is not world:
            require_protocol(world, RangeScanner, self.name)
            self._checked = world
            self._memo.bind(world)
        g = self.geometry
        mx = g.max_range
        key, r = self._memo.lookup(world)
        if r is None:
            r = np.array(world.range_scan(g.bearings, mx, offset=self.offset), dtype=float)
            r.setflags(write=False)
            self._memo.store(key, r)
        if self.noise > 0:
            out = np.empty(len(r))
            kernels.noisy_ranges(r, self._next_noise(), mx, self.noise_on_max, out)
            r = out
        return LaserScan(r, g)
