"""The colour-blob camera that sees the door markers: Blob, BlobView and the BlobCamera model.

A robot plugin registers a subclass with its own ``name`` and default parameters
(class attribute ``DEFAULTS``: any of ``fov``, ``max_range``, ``width``, ``height``,
``offset``)."""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..interfaces import Sensor
from ..protocols import MarkerCamera
from ..validation import check_count, check_number
from .sensing import StillMemo, check_offset, require_protocol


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

    requires = (MarkerCamera,)
    #: The parameters' defaults (a robot's subclass overrides them).
    DEFAULTS: dict = {"fov": 60.0, "max_range": 8.0, "width": 80, "height": 60, "offset": (0.0, 0.0)}

    def __init__(self, fov: float | None = None, max_range: float | None = None, width: int | None = None,
                 height: int | None = None, offset: Sequence[float] | None = None, round_pixels: bool = False,
                 reuse_when_still: bool = True):
        d = self.DEFAULTS
        fov, max_range = d["fov"] if fov is None else fov, d["max_range"] if max_range is None else max_range
        width, height = d["width"] if width is None else width, d["height"] if height is None else height
        offset = d["offset"] if offset is None else offset
        self.fov = check_number("fov", fov, low=0.0, high=360.0, strict_low=True)
        self.max_range = check_number("max_range", max_range, low=0.0, strict_low=True)
        self.width = check_count("width", width)
        self.height = check_count("height", height)
        self.offset = check_offset("offset", offset)
        self.round_pixels = bool(round_pixels)
        self._hfov = math.radians(self.fov)
        self._vfov = self._hfov * self.height / self.width
        self._half = self._hfov / 2
        self._px_h = self.width / self._hfov
        self._px_v = self.height / self._vfov
        self._memo = StillMemo(reuse_when_still)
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
            require_protocol(world, MarkerCamera, self.name)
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
