"""The Pioneer 3-DX rear sonar ring: transducer layout, the SonarScan reading and the SonarSensor."""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from arbiter_core import ArbiterInputError, Sensor
from arbiter_core.protocols import SonarRays
from arbiter_core.validation import check_count, check_number

from arbiter_core.robotkit.sensing import StillMemo, require_protocol


#: The eight rear transducers of Stage's ``p3dx_sonar`` (pioneer.inc, indices 8-15):
#: (x, y) on the robot (m) and bearing (deg). Stage lists the 130 degree transducer at
#: x = -0.103, which breaks the ring's mirror symmetry (its twin at -130 degrees sits at
#: x = -0.203); we take it to be a typo and use -0.203.
P3DX_REAR_SONAR: tuple[tuple[float, float, float], ...] = (
    (-0.157, -0.136, -90.0),
    (-0.203, -0.119, -130.0),
    (-0.237, -0.078, -150.0),
    (-0.255, -0.027, -170.0),
    (-0.255, 0.027, 170.0),
    (-0.237, 0.078, 150.0),
    (-0.203, 0.119, 130.0),
    (-0.157, 0.136, 90.0),
)


class SonarScan:
    """The rear sonar ring's ranges (m), one per transducer; E_av cached.

    With a lazy sensor the ranges are cast on first access, which must happen before
    the world moves (the episode loop reads the detector's inputs right away); a lazy
    scan accessed after the world's time has advanced raises ``RuntimeError``.
    """

    __slots__ = ("_ranges", "_eav", "_world", "_sensor", "_stamp")

    def __init__(self, ranges: np.ndarray | None, *, world: Any = None, sensor: "SonarSensor | None" = None,
                 stamp: Any = None):
        self._ranges = ranges
        self._eav = None
        self._world = world
        self._sensor = sensor
        self._stamp = stamp

    @classmethod
    def synthetic(cls, ranges: Sequence[float]) -> "SonarScan":
        return cls(np.asarray(ranges, dtype=float))

    @property
    def ranges(self) -> np.ndarray:
        if self._ranges is None:
            world = self._world
            if _stamp(world) != self._stamp:
                raise RuntimeError("sonar: a lazy reading was first accessed after the world moved; "
                                   "construct the sonar sensor with lazy=False to read it later")
            self._ranges = self._sensor._cast(world)
            self._world = self._sensor = None
        return self._ranges

    @property
    def e_av(self) -> float:
        """E_av: the mean rear sonar range (m); a transducer without echo reads its maximum."""
        if self._eav is None:
            r = self.ranges
            self._eav = float(r.sum()) / len(r)
        return self._eav

    def as_array(self) -> np.ndarray:
        """The eight ranges (m), in transducer order (casts a lazy reading)."""
        return self.ranges

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SonarScan):
            return NotImplemented
        return bool(np.array_equal(self.ranges, other.ranges))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"SonarScan({np.round(self.ranges, 3).tolist()})"


def _stamp(world: Any) -> Any:
    t = getattr(world, "time", None)
    return t if t is not None else id(world)


class SonarSensor(Sensor):
    """The eight rear sonars of the Pioneer 3-DX ring (Stage ``p3dx_sonar`` 8-15).

    Each transducer casts ``rays`` rays evenly over its ``cone`` (deg, 30) from its own
    position on the robot; the nearest return wins, then the range is clipped to
    [``min_range``, ``max_range``] (0.1 m, 5 m): a transducer with no echo within 5 m
    reads 5 m, one closer than 0.1 m reads 0.1 m.

    Parameters: ``transducers`` ((x, y, bearing_deg) triples, default
    :data:`P3DX_REAR_SONAR`), ``cone`` (30), ``rays`` (5), ``min_range`` (0.1),
    ``max_range`` (5.0), ``inset_radius`` (0.24 m: a transducer further than this from
    the robot's centre is moved radially onto that circle, so that it never pokes
    through a wall the 0.25 m disc touches; 0 disables), ``lazy`` (True: cast only when
    E_av is needed, i.e. when the robot looks stalled), ``reuse_when_still`` (True: in a
    Simulation, reuse the last cast while the pose and the doors crossed are unchanged).

    The world casts the whole ring in one call (:class:`~arbiter_core.protocols.SonarRays`:
    one robot-frame origin per ray).
    """

    name = "sonar"
    requires = (SonarRays,)

    def __init__(self, transducers: Sequence[Sequence[float]] = P3DX_REAR_SONAR, cone: float = 30.0,
                 rays: int = 5, min_range: float = 0.1, max_range: float = 5.0,
                 inset_radius: float = 0.24, lazy: bool = True, reuse_when_still: bool = True):
        try:
            tr = [(float(x), float(y), float(a)) for x, y, a in transducers]
        except (TypeError, ValueError):
            raise ArbiterInputError(
                f"transducers: expected (x, y, bearing_deg) triples, got {transducers!r}") from None
        if not tr:
            raise ArbiterInputError("transducers: expected at least one transducer")
        self.cone = check_number("cone", cone, low=0.0)
        self.rays = check_count("rays", rays, 1)
        self.min_range = check_number("min_range", min_range, low=0.0)
        self.max_range = check_number("max_range", max_range, low=0.0, strict_low=True)
        if self.min_range >= self.max_range:
            raise ArbiterInputError(f"min_range: expected less than max_range={self.max_range:g}, got {min_range!r}")
        self.inset_radius = check_number("inset_radius", inset_radius, low=0.0)
        self.lazy = bool(lazy)
        half = math.radians(self.cone) / 2
        spread = np.linspace(-half, half, self.rays) if self.rays > 1 else np.zeros(1)
        self._beams: list[tuple[tuple[float, float], np.ndarray]] = []
        for x, y, a in tr:
            d = math.hypot(x, y)
            if self.inset_radius > 0 and d > self.inset_radius:
                x, y = x * self.inset_radius / d, y * self.inset_radius / d
            self._beams.append(((x, y), math.radians(a) + spread))
        self.bearings = np.array([math.radians(a) for _, _, a in tr])
        self.positions = np.array([p for p, _ in self._beams])
        self._n = len(tr)
        # the whole ring as one ray set, for worlds that take one origin per ray
        self._all_bearings = np.concatenate([b for _, b in self._beams])
        self._all_origins = np.repeat(self.positions, self.rays, axis=0)
        self._memo = StillMemo(reuse_when_still)
        self._checked = None

    def reset(self, rng: np.random.Generator) -> None:
        self._checked = None

    def array_bounds(self) -> tuple[float, float]:
        """(low, high) of :meth:`SonarScan.as_array`."""
        return self.min_range, self.max_range

    def _cast(self, world: Any) -> np.ndarray:
        key, out = self._memo.lookup(world)
        if out is None:
            out = self._cast_now(world)
            out.setflags(write=False)
            self._memo.store(key, out)
        return out

    def _cast_now(self, world: Any) -> np.ndarray:
        mx = self.max_range
        r = np.asarray(world.range_rays(self._all_origins, self._all_bearings, mx), dtype=float)
        out = r.reshape(self._n, self.rays).min(axis=1)
        np.clip(out, self.min_range, mx, out=out)
        return out

    def read(self, world: Any) -> SonarScan:
        if self._checked is not world:
            require_protocol(world, SonarRays, self.name)
            self._checked = world
            self._memo.bind(world)
        if self.lazy:
            return SonarScan(None, world=world, sensor=self, stamp=_stamp(world))
        return SonarScan(self._cast(world))
