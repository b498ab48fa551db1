"""A tiny analytic world of wall segments and markers for the Pioneer sensor tests.

``SegmentWorld`` implements the core protocols RangeScanner, SonarRays, MarkerCamera,
Odometer and CollisionSensor by exact ray-segment intersection; the robot is placed with
``pose`` and the odometer is set by hand. The tests at the bottom check the fake
itself, so that the sensor tests stand on firm ground.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from arbiter_core.protocols import (CollisionSensor, MarkerCamera, MarkerSighting, Odometer,
                                    RangeScanner)


def box(x0, y0, x1, y1):
    """The four walls of an axis-aligned rectangle."""
    return [((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))]


class SegmentWorld:
    """Walls (segments), markers ((x, y, size) squares facing the robot) and a robot pose."""

    def __init__(self, walls, markers=(), pose=(0.0, 0.0, 0.0), odometer=0.0, collided=False,
                 marker_height=None):
        self.walls = np.array(walls, dtype=float).reshape(-1, 2, 2)
        self.markers = [tuple(map(float, m)) for m in markers]
        self.marker_height = marker_height
        self.pose = tuple(map(float, pose))
        self.odometer = float(odometer)
        self.collided = bool(collided)
        self.time = 0.0
        self.scans = 0

    def _origin(self, offset):
        x, y, th = self.pose
        c, s = math.cos(th), math.sin(th)
        return x + c * offset[0] - s * offset[1], y + s * offset[0] + c * offset[1]

    def _cast(self, ox, oy, phi, max_range):
        dx, dy = np.cos(phi)[:, None], np.sin(phi)[:, None]
        a, b = self.walls[:, 0], self.walls[:, 1]
        ex, ey = (b - a)[:, 0][None, :], (b - a)[:, 1][None, :]
        wx, wy = (a[:, 0] - ox)[None, :], (a[:, 1] - oy)[None, :]
        den = dx * ey - dy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * ey - wy * ex) / den
            u = (wx * dy - wy * dx) / den
        ok = (np.abs(den) > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
        t = np.where(ok, t, np.inf).min(axis=1)
        return np.minimum(t, max_range)

    def range_scan(self, bearings, max_range, *, offset=(0.0, 0.0)):
        self.scans += 1
        ox, oy = self._origin(offset)
        return self._cast(ox, oy, self.pose[2] + np.asarray(bearings, dtype=float), float(max_range))

    def range_rays(self, origins, bearings, max_range):
        self.scans += 1
        return np.array([self._cast(*self._origin(o), np.array([self.pose[2] + b]), float(max_range))[0]
                         for o, b in zip(np.asarray(origins, dtype=float), np.asarray(bearings, dtype=float))])

    def visible_markers(self, fov, max_range, *, offset=(0.0, 0.0)):
        ox, oy = self._origin(offset)
        out = []
        for k, (mx, my, size) in enumerate(self.markers):
            dist = math.hypot(mx - ox, my - oy)
            if dist > max_range:
                continue
            bearing = math.atan2(my - oy, mx - ox) - self.pose[2]
            bearing = math.atan2(math.sin(bearing), math.cos(bearing))
            if abs(bearing) > fov / 2:
                continue
            hit = self._cast(ox, oy, np.array([self.pose[2] + bearing]), dist)[0]
            if hit < dist - 1e-9:
                continue          # hidden by a wall
            w = 2 * math.atan2(size / 2, dist)
            h = 2 * math.atan2((self.marker_height or size) / 2, dist)
            out.append(MarkerSighting(k, bearing, dist, w, h))
        out.sort(key=lambda s: s.distance)
        return out


def test_fake_implements_the_protocols():
    w = SegmentWorld(box(-1, -1, 1, 1))
    for proto in (RangeScanner, MarkerCamera, Odometer, CollisionSensor):
        assert isinstance(w, proto)


def test_fake_ranges_in_a_box():
    w = SegmentWorld(box(-1, -2, 3, 2), pose=(0, 0, 0))
    r = w.range_scan(np.radians([0, 90, 180, -90]), 8.0)
    assert r == pytest.approx([3, 2, 1, 2])
    w.pose = (0, 0, math.pi / 2)
    assert w.range_scan(np.array([0.0]), 8.0)[0] == pytest.approx(2)
    assert w.range_scan(np.array([0.0]), 1.5)[0] == pytest.approx(1.5)
    # offset is in the robot frame: 0.5 m ahead of a robot facing +y
    assert w.range_scan(np.array([0.0]), 8.0, offset=(0.5, 0.0))[0] == pytest.approx(1.5)


def test_fake_markers_hidden_by_walls():
    walls = box(-5, -5, 5, 5) + [((2, -1), (2, 1))]
    w = SegmentWorld(walls, markers=[(4, 0, 0.4), (4, 3, 0.4)])
    seen = w.visible_markers(math.radians(180), 8.0)
    assert [s.marker for s in seen] == [1]
    assert seen[0].bearing == pytest.approx(math.atan2(3, 4))
