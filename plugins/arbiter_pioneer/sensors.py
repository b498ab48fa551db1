"""Sensor models of the simulated Pioneer 3-DX: SICK laser, rear sonar ring, blob camera, odometry.

Each sensor talks to the world only through the core protocols of
:mod:`arbiter_core.protocols` (``RangeScanner``, ``MarkerCamera``, ``Odometer``) and
returns a small slotted reading object. Readings cache the metrics derived from
them (Z_min, Z_av, R_min, Z_max, E_av, ...) so that the detector, the antibodies and
the reinforcer compute each at most once per reading.

Bearings follow the core convention: robot frame, 0 straight ahead, positive
counter-clockwise (to the robot's left), radians.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from arbiter_core import ArbiterInputError, Sensor
from arbiter_core.protocols import MarkerCamera, Odometer, RangeScanner, Simulation

DEG = math.pi / 180.0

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


def _number(name: str, value: Any, *, low: float | None = None, high: float | None = None,
            strict_low: bool = False) -> float:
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


def _count(name: str, value: Any, low: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ArbiterInputError(f"{name}: expected an integer >= {low}, got {value!r}")
    return int(value)


def _offset(name: str, value: Any) -> tuple[float, float]:
    try:
        x, y = value
        return (_number(name, x), _number(name, y))
    except (TypeError, ValueError):
        raise ArbiterInputError(f"{name}: expected an (x, y) pair in metres, got {value!r}") from None


def _require(world: Any, protocol: type, sensor: str) -> None:
    if not isinstance(world, protocol):
        raise ArbiterInputError(
            f"sensor {sensor!r}: the world {type(world).__name__} does not implement {protocol.__name__}")


class _Memo:
    """Reuse of a sensor's last world query while the robot stands still.

    In a :class:`~arbiter_core.protocols.Simulation` the geometry changes only when a door
    closes behind the robot, so what a sensor sees is a function of the robot's pose and
    the number of doors crossed. While both stay the same (a stalled robot: a blocked
    step leaves the pose exactly as it was) the last query's answer is reused; noise is
    still drawn afresh. Worlds that are not Simulations (robot adapters, fakes) are always
    queried. ``reuse_when_still=False`` turns it off.
    """

    __slots__ = ("enabled", "world", "key", "value")

    def __init__(self, enabled: bool):
        self.enabled = bool(enabled)
        self.world = None
        self.key = None
        self.value = None

    def bind(self, world: Any) -> None:
        self.world = world if self.enabled and isinstance(world, Simulation) else None
        self.key = self.value = None

    def clear(self) -> None:
        self.key = self.value = None

    def lookup(self, world: Any) -> tuple[Any, Any]:
        """(key, cached value or None) for the world's current state."""
        if world is not self.world:
            return None, None
        key = (world.pose, world.doors_crossed)
        return key, (self.value if key == self.key else None)

    def store(self, key: Any, value: Any) -> None:
        if key is not None:
            self.key, self.value = key, value


# ---------------------------------------------------------------------------------------
# Laser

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
    unchanged (fresh noise is still added); see :class:`_Memo`.
    """

    name = "laser"
    requires = (RangeScanner,)

    def __init__(self, fov: float = 180.0, samples: int = 181, max_range: float = 8.0,
                 noise: float = 0.01, offset: Sequence[float] = (0.15, 0.0),
                 noise_on_max: bool = False, left_first: bool = True, reuse_when_still: bool = True):
        self.fov = _number("fov", fov, low=0.0, high=360.0, strict_low=True)
        self.samples = _count("samples", samples, 1)
        self.max_range = _number("max_range", max_range, low=0.0, strict_low=True)
        self.noise = _number("noise", noise, low=0.0)
        self.offset = _offset("offset", offset)
        self.noise_on_max = bool(noise_on_max)
        half = math.radians(self.fov) / 2
        bearings = np.linspace(-half, half, self.samples) if self.samples > 1 else np.zeros(1)
        self.geometry = LaserGeometry(bearings, self.max_range, 6, bool(left_first))
        self._memo = _Memo(reuse_when_still)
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
            _require(world, RangeScanner, self.name)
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
            nz = self._next_noise()
            if self.noise_on_max:
                r = r + nz
            else:
                r = r + nz * (r < mx)
            np.maximum(r, 0.0, out=r)
            np.minimum(r, mx, out=r)
        return LaserScan(r, g)


# ---------------------------------------------------------------------------------------
# Sonar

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

    A world whose ``supports_ray_origins`` attribute is true takes the whole ring in one
    ``range_scan`` call (``offset`` as one robot-frame origin per ray, n x 2); any other
    RangeScanner gets one call per transducer. Both give the same ranges.
    """

    name = "sonar"
    requires = (RangeScanner,)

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
        self.cone = _number("cone", cone, low=0.0)
        self.rays = _count("rays", rays, 1)
        self.min_range = _number("min_range", min_range, low=0.0)
        self.max_range = _number("max_range", max_range, low=0.0, strict_low=True)
        if self.min_range >= self.max_range:
            raise ArbiterInputError(f"min_range: expected less than max_range={self.max_range:g}, got {min_range!r}")
        self.inset_radius = _number("inset_radius", inset_radius, low=0.0)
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
        self._memo = _Memo(reuse_when_still)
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
        if getattr(world, "supports_ray_origins", False):
            r = np.asarray(world.range_scan(self._all_bearings, mx, offset=self._all_origins), dtype=float)
            out = r.reshape(self._n, self.rays).min(axis=1)
        else:
            out = np.empty(self._n)
            for k, (off, b) in enumerate(self._beams):
                out[k] = world.range_scan(b, mx, offset=off).min()
        np.clip(out, self.min_range, mx, out=out)
        return out

    def read(self, world: Any) -> SonarScan:
        if self._checked is not world:
            _require(world, RangeScanner, self.name)
            self._checked = world
            self._memo.bind(world)
        if self.lazy:
            return SonarScan(None, world=world, sensor=self, stamp=_stamp(world))
        return SonarScan(self._cast(world))


# ---------------------------------------------------------------------------------------
# Blob camera

class Blob:
    """One blob: the marker it shows, its bearing (rad), apparent area (px) and distance (m)."""

    __slots__ = ("marker", "bearing", "area", "distance")

    def __init__(self, marker: int, bearing: float, area: float, distance: float):
        self.marker, self.bearing, self.area, self.distance = marker, bearing, area, distance

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Blob):
            return NotImplemented
        return (self.marker, self.bearing, self.area, self.distance) == (
            other.marker, other.bearing, other.area, other.distance)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (f"Blob(marker={self.marker}, bearing={math.degrees(self.bearing):.1f}deg, "
                f"area={self.area:.1f}px, distance={self.distance:.2f}m)")


class BlobView:
    """The blobs a camera sees, largest first; ``blobs[0]`` is the one tracked."""

    __slots__ = ("blobs",)

    def __init__(self, blobs: tuple[Blob, ...] = ()):
        self.blobs = blobs

    @property
    def seen(self) -> bool:
        return bool(self.blobs)

    @property
    def primary(self) -> Blob | None:
        return self.blobs[0] if self.blobs else None

    def find(self, marker: int) -> Blob | None:
        """The blob of ``marker``, if in view."""
        for b in self.blobs:
            if b.marker == marker:
                return b
        return None

    def as_array(self) -> np.ndarray:
        """``[seen, bearing (rad), area (px)]`` of the primary blob; zeros when none is in view."""
        b = self.primary
        return np.array([1.0, b.bearing, b.area]) if b is not None else np.zeros(3)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, BlobView):
            return NotImplemented
        return self.blobs == other.blobs

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"BlobView({list(self.blobs)})"


class BlobCamera(Sensor):
    """A colour-blob camera (Stage blobfinder) that sees the cyan door markers.

    Markers whose centre lies within the ``fov`` (deg, 60) and ``max_range`` (m, 8)
    and that walls do not hide (the world's ``visible_markers`` decides) become blobs in
    an ``width`` x ``height`` image (80 x 60 px). The image's vertical field of view is
    ``fov * height / width`` (45 degrees: square pixels). A blob's apparent size is its
    pixel area: the part of the marker's angular width inside the horizontal field of
    view times its angular height (capped at the vertical field of view), each scaled
    to pixels; unrounded (``round_pixels=True`` rounds each side to whole pixels, at
    least one). Blobs are ordered largest first. ``offset``: the camera's (x, y) on the
    robot (m, (0, 0): "placed centrally"). ``reuse_when_still`` (True): in a Simulation,
    reuse the last view while the pose and the doors crossed are unchanged.
    """

    name = "camera"
    requires = (MarkerCamera,)

    def __init__(self, fov: float = 60.0, max_range: float = 8.0, width: int = 80, height: int = 60,
                 offset: Sequence[float] = (0.0, 0.0), round_pixels: bool = False,
                 reuse_when_still: bool = True):
        self.fov = _number("fov", fov, low=0.0, high=360.0, strict_low=True)
        self.max_range = _number("max_range", max_range, low=0.0, strict_low=True)
        self.width = _count("width", width)
        self.height = _count("height", height)
        self.offset = _offset("offset", offset)
        self.round_pixels = bool(round_pixels)
        self._hfov = math.radians(self.fov)
        self._vfov = self._hfov * self.height / self.width
        self._half = self._hfov / 2
        self._px_h = self.width / self._hfov
        self._px_v = self.height / self._vfov
        self._memo = _Memo(reuse_when_still)
        self._checked = None

    def reset(self, rng: np.random.Generator) -> None:
        self._checked = None

    def array_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of :meth:`BlobView.as_array`: seen in [0, 1], bearing within the
        field of view, area up to the whole image."""
        return (np.array([0.0, -self._half, 0.0]),
                np.array([1.0, self._half, float(self.width * self.height)]))

    @property
    def vertical_fov(self) -> float:
        """The vertical field of view (deg)."""
        return math.degrees(self._vfov)

    def area(self, bearing: float, angular_width: float, angular_height: float) -> float:
        """Pixel area of a marker seen at ``bearing`` subtending the given angles (rad)."""
        half = self._half
        lo = max(bearing - angular_width / 2, -half)
        hi = min(bearing + angular_width / 2, half)
        w = max(0.0, hi - lo) * self._px_h
        h = min(angular_height, self._vfov) * self._px_v
        if self.round_pixels:
            w, h = max(1.0, round(w)), max(1.0, round(h))
        return w * h

    def read(self, world: Any) -> BlobView:
        if self._checked is not world:
            _require(world, MarkerCamera, self.name)
            self._checked = world
            self._memo.bind(world)
        key, view = self._memo.lookup(world)
        if view is not None:
            return view
        sightings = world.visible_markers(self._hfov, self.max_range, offset=self.offset)
        if not sightings:
            view = BlobView(())
        else:
            blobs = [Blob(s.marker, s.bearing, self.area(s.bearing, s.angular_width, s.angular_height),
                          s.distance) for s in sightings]
            if len(blobs) > 1:
                blobs.sort(key=lambda b: -b.area)
            view = BlobView(tuple(blobs))
        self._memo.store(key, view)
        return view


# ---------------------------------------------------------------------------------------
# Odometry

class Odometry:
    """The odometer's total path length (m) at the moment of reading."""

    __slots__ = ("total",)

    def __init__(self, total: float):
        self.total = total

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Odometry):
            return NotImplemented
        return self.total == other.total

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Odometry(total={self.total:.3f})"


class OdometrySensor(Sensor):
    """Odometry: the world's total path length (m).

    The reading is the running total rather than a per-iteration difference, so it
    does not matter how often it is read (an antibody that ``needs`` it would read it
    every physics step). The distance travelled over an iteration is the difference of
    two readings: the detector keeps the previous iteration's total; the reinforcer
    subtracts ``before`` from ``after``.
    """

    name = "odometry"
    requires = (Odometer,)

    def __init__(self):
        self._checked = None

    def read(self, world: Any) -> Odometry:
        if self._checked is not world:
            _require(world, Odometer, self.name)
            self._checked = world
        return Odometry(float(world.odometer))
