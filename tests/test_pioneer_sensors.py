"""The Pioneer's sensor models against small analytic worlds."""
from __future__ import annotations

import math

import numpy as np
import pytest

from arbiter_core import ArbiterInputError
from arbiter_core.testing import FakeWorld, check_sensor
from arbiter_pioneer.camera import BlobCamera
from arbiter_pioneer.laser import LaserScan, LaserSensor, sector_indices
from arbiter_pioneer.odometry import OdometrySensor
from arbiter_pioneer.sonar import P3DX_REAR_SONAR, SonarSensor
from test_pioneer_fakes import SegmentWorld, box


def rng(seed=0):
    return np.random.default_rng(seed)


# -- laser ----------------------------------------------------------------------------

def test_laser_geometry_181_samples_over_180_degrees():
    laser = LaserSensor()
    b = np.degrees(laser.geometry.bearings)
    assert len(b) == 181
    assert b[0] == pytest.approx(-90) and b[90] == pytest.approx(0) and b[-1] == pytest.approx(90)
    assert np.diff(b) == pytest.approx(np.ones(180))


def test_laser_reads_exact_ranges_without_noise():
    w = SegmentWorld(box(-1, -2, 3, 2))
    laser = LaserSensor(noise=0.0, offset=(0, 0))
    laser.reset(rng())
    scan = laser.read(w)
    r = scan.ranges
    assert r[90] == pytest.approx(3.0)          # ahead
    assert r[0] == pytest.approx(2.0)           # right (-90)
    assert r[180] == pytest.approx(2.0)         # left (+90)
    assert r[135] == pytest.approx(2 * math.sqrt(2))  # +45: the top wall at (2, 2)
    assert scan.z_min == pytest.approx(2.0)


def test_laser_noise_is_gaussian_seeded_and_clipped():
    w = SegmentWorld(box(-10, -10, 3, 10))
    laser = LaserSensor(noise=0.01)
    laser.reset(rng(1))
    a = laser.read(w).ranges
    laser.reset(rng(1))
    b = laser.read(w).ranges
    assert np.array_equal(a, b)
    exact = LaserSensor(noise=0.0).read(w).ranges
    err = np.concatenate([laser.read(w).ranges - exact for _ in range(50)])
    hit = np.tile(exact < 8.0, 50)
    assert abs(err[hit].std() - 0.01) < 0.001
    assert np.all(err[~hit] == 0)               # rays without return read exactly max_range
    noisy = LaserSensor(noise=0.5, noise_on_max=True)
    noisy.reset(rng(2))
    r = noisy.read(SegmentWorld(box(-0.3, -20, 0.3, 20))).ranges
    assert r.min() >= 0.0 and r.max() <= 8.0


def test_laser_offset_and_max_range():
    w = SegmentWorld(box(-1, -20, 3, 20))
    assert LaserSensor().offset == (0.15, 0.0)               # at the front of the robot
    assert LaserSensor(noise=0).read(w).ranges[90] == pytest.approx(2.85)
    assert LaserSensor(noise=0, offset=(0.5, 0)).read(w).ranges[90] == pytest.approx(2.5)
    assert LaserSensor(noise=0, max_range=2.0).read(w).ranges[90] == pytest.approx(2.0)


def test_sectors_follow_the_left_first_convention():
    s = sector_indices(np.radians(np.arange(-90, 91)))
    by_deg = dict(zip(range(-90, 91), s))
    assert {by_deg[d] for d in range(60, 91)} == {1}
    assert {by_deg[d] for d in range(30, 60)} == {2}
    assert {by_deg[d] for d in range(0, 30)} == {3}
    assert {by_deg[d] for d in range(-29, 0)} == {4}
    assert {by_deg[d] for d in range(-59, -29)} == {5}
    assert {by_deg[d] for d in range(-90, -59)} == {6}
    mirrored = sector_indices(np.radians(np.arange(-90, 91)), left_first=False)
    assert np.array_equal(mirrored, 7 - s)


def test_scan_metrics():
    r = np.full(181, 5.0)
    r[150] = 0.4       # +60 deg: left, sector 1
    r[100] = 8.0       # +10 deg
    scan = LaserScan.synthetic(r)
    assert scan.z_min == 0.4 and scan.r_min == 1
    assert scan.z_min_bearing == pytest.approx(math.radians(60))
    assert scan.z_av == pytest.approx(r.mean())
    assert scan.z_max == 8.0 and scan.z_max_bearing == pytest.approx(math.radians(10))
    r = np.full(181, 8.0)          # ties at the maximum: the one nearest ahead wins
    r[85:96] = 3.0
    scan = LaserScan.synthetic(r)
    assert abs(math.degrees(scan.z_max_bearing)) == pytest.approx(6)


# -- sonar ----------------------------------------------------------------------------

def test_sonar_uses_the_p3dx_rear_bearings():
    sonar = SonarSensor()
    assert np.degrees(sonar.bearings).tolist() == [-90, -130, -150, -170, 170, 150, 130, 90]
    assert len(P3DX_REAR_SONAR) == 8


def test_rear_sonars_see_a_wall_behind_not_one_in_front():
    sonar = SonarSensor(lazy=False)
    behind = SegmentWorld([((-0.5, -5), (-0.5, 5))])
    ahead = SegmentWorld([((0.5, -5), (0.5, 5))])
    rb, ra = sonar.read(behind).ranges, sonar.read(ahead).ranges
    # the four rear-facing transducers (-130..130) see the wall 0.5 m behind the centre
    assert np.all(rb[1:7] < 0.5)
    assert np.all(ra[1:7] == 5.0)
    assert ra.min() > 2.0      # the +-90 degree cones just graze the front wall far to the side
    assert 0.35 < sonar.read(behind).e_av < 3.0 < sonar.read(ahead).e_av
    close_behind = SegmentWorld([((-0.3, -5), (-0.3, 5))])    # 5 cm behind the 0.25 m disc
    assert sonar.read(close_behind).e_av < 0.35


def test_sonar_ranges_start_at_the_transducer():
    # a wall 1 m behind the centre: the -170/170 transducers sit ~0.24 m back (inset) and read ~0.76 m
    w = SegmentWorld([((-1.0, -5), (-1.0, 5))])
    exact = SonarSensor(lazy=False, rays=1, inset_radius=0.0).read(w).ranges
    x = np.array([t[0] for t in P3DX_REAR_SONAR])
    a = np.radians([t[2] for t in P3DX_REAR_SONAR])
    with np.errstate(divide="ignore"):
        expect = np.where(np.cos(a) < 0, (-1.0 - x) / np.cos(a), np.inf)
    expect = np.clip(expect, 0.1, 5.0)
    assert exact == pytest.approx(expect)


def test_sonar_cone_nearest_ray_wins_and_clips():
    # a post 1 m away at 10 degrees off the -170 transducer's axis: inside the 30 degree cone
    x0, y0 = -0.255, -0.027
    phi = math.radians(-170 + 10)
    px, py = x0 + math.cos(phi), y0 + math.sin(phi)
    post = box(px - 0.02, py - 0.02, px + 0.02, py + 0.02)
    w = SegmentWorld(post)
    narrow = SonarSensor(lazy=False, rays=1, inset_radius=0).read(w).ranges
    wide = SonarSensor(lazy=False, rays=7, cone=30, inset_radius=0).read(w).ranges
    assert narrow[3] == 5.0
    assert wide[3] == pytest.approx(1.0, abs=0.05)
    close = SegmentWorld([((-0.28, -5), (-0.28, 5))])
    assert SonarSensor(lazy=False).read(close).ranges.min() == pytest.approx(0.1)


def test_lazy_sonar_casts_only_when_used():
    w = SegmentWorld([((-0.5, -5), (-0.5, 5))])
    sonar = SonarSensor(lazy=True)
    scan = sonar.read(w)
    assert w.scans == 0
    assert scan.e_av < 5.0 and w.scans == 1
    scan.e_av
    assert w.scans == 1                          # cached
    stale = sonar.read(w)
    w.time += 0.1                                # the world moved on before anyone looked
    with pytest.raises(RuntimeError, match="lazy=False"):
        stale.e_av


# -- camera ---------------------------------------------------------------------------

def test_camera_sees_markers_in_its_field_of_view_largest_first():
    markers = [(4, 0, 0.4), (2, 0.5, 0.4), (2, 3, 0.4), (-3, 0, 0.4)]
    w = SegmentWorld(box(-10, -10, 10, 10), markers=markers)
    view = BlobCamera().read(w)
    assert [b.marker for b in view.blobs] == [1, 0]       # 2 is at 56 deg (outside 30), 3 behind
    assert view.primary.bearing == pytest.approx(math.atan2(0.5, 2))
    assert view.find(0).bearing == pytest.approx(0.0)
    assert view.find(3) is None


def test_camera_pixel_area_from_angular_size():
    cam = BlobCamera()
    assert cam.vertical_fov == pytest.approx(45.0)
    # a marker subtending 6 x 4.5 degrees ahead: 8 x 6 pixels
    assert cam.area(0.0, math.radians(6), math.radians(4.5)) == pytest.approx(48.0)
    # half out of the image at the edge: half the width counts
    assert cam.area(math.radians(30), math.radians(6), math.radians(4.5)) == pytest.approx(24.0)
    # bigger than the image: capped at 80 x 60
    assert cam.area(0.0, math.radians(100), math.radians(100)) == pytest.approx(4800.0)
    assert BlobCamera(round_pixels=True).area(0.0, math.radians(0.1), math.radians(0.1)) == 1.0
    w = SegmentWorld(box(-10, -10, 10, 10), markers=[(2, 0, 0.4)])
    b = cam.read(w).primary
    side = 2 * math.atan2(0.2, 2)
    assert b.area == pytest.approx((side / math.radians(60) * 80) * (side / math.radians(45) * 60))


def test_camera_hidden_marker_and_range():
    w = SegmentWorld(box(-20, -20, 20, 20) + [((1, -1), (1, 1))], markers=[(3, 0, 0.4), (9, -1, 0.4)])
    assert not BlobCamera().read(w).seen
    assert [b.marker for b in BlobCamera(max_range=10).read(w).blobs] == []    # both behind the wall
    w = SegmentWorld(box(-20, -20, 20, 20), markers=[(9, 0, 0.4)])
    assert not BlobCamera().read(w).seen and BlobCamera(max_range=10).read(w).seen


# -- odometry -------------------------------------------------------------------------

def test_odometry_reports_the_running_total():
    w = SegmentWorld(box(-1, -1, 1, 1), odometer=1.25)
    odo = OdometrySensor()
    assert odo.read(w).total == 1.25
    w.odometer = 2.0
    assert odo.read(w).total == 2.0


# -- contracts and bad input ------------------------------------------------------------

@pytest.mark.parametrize("name", ["laser", "sonar", "camera", "odometry"])
def test_sensor_conformance(name):
    check_sensor(name, FakeWorld(), max_examples=15)


def test_sensors_need_their_protocols():
    class Nothing:
        pass
    for s in (LaserSensor(), SonarSensor(), BlobCamera(), OdometrySensor()):
        with pytest.raises(ArbiterInputError, match="does not implement"):
            s.read(Nothing())


@pytest.mark.parametrize("cls, kwargs, word", [
    (LaserSensor, {"samples": 0}, "samples"),
    (LaserSensor, {"noise": -1}, "noise"),
    (LaserSensor, {"max_range": 0}, "max_range"),
    (LaserSensor, {"offset": (1,)}, "offset"),
    (LaserSensor, {"fov": "wide"}, "fov"),
    (SonarSensor, {"rays": 0}, "rays"),
    (SonarSensor, {"min_range": 6}, "min_range"),
    (SonarSensor, {"transducers": [(1, 2)]}, "transducers"),
    (SonarSensor, {"transducers": []}, "transducers"),
    (BlobCamera, {"fov": 0}, "fov"),
    (BlobCamera, {"width": 0}, "width"),
])
def test_bad_sensor_parameters_name_the_argument(cls, kwargs, word):
    with pytest.raises(ArbiterInputError, match=word):
        cls(**kwargs)


def test_readings_as_arrays_within_bounds():
    w = SegmentWorld(box(-2, -2, 3, 2), markers=[(2.9, 0.5, 0.4)])
    for sensor in (LaserSensor(), SonarSensor(), BlobCamera()):
        a = sensor.read(w).as_array()
        low, high = sensor.array_bounds()
        assert a.dtype == float and np.all(a >= low) and np.all(a <= high)
    assert LaserSensor().read(w).as_array().shape == (181,)
    assert SonarSensor().read(w).as_array().shape == (8,)
    seen = BlobCamera().read(w).as_array()
    assert seen[0] == 1.0 and seen[1] == pytest.approx(math.atan2(0.5, 2.9)) and seen[2] > 0
    assert np.array_equal(BlobCamera().read(SegmentWorld(box(-2, -2, 3, 2))).as_array(), np.zeros(3))


def test_sonar_ring_is_one_call_of_sonar_rays_and_each_transducer_reads_its_nearest_ray():
    walls = box(-0.6, -0.9, 2, 0.7) + [((-0.4, -0.3), (-0.35, 0.2))]
    for pose in [(0, 0, 0), (0.3, 0.1, 2.0), (0.5, -0.2, -2.5)]:
        world = SegmentWorld(walls, pose=pose)
        sonar = SonarSensor(lazy=False)
        got = sonar.read(world).ranges
        assert world.scans == 1
        spread = np.radians(np.linspace(-15, 15, 5))
        want = [np.clip(world.range_scan(b + spread, 5.0, offset=tuple(p)).min(), 0.1, 5.0)
                for p, b in zip(sonar.positions, sonar.bearings)]
        assert np.allclose(got, want, rtol=0, atol=1e-12)


def test_still_robot_reuses_the_last_query_in_a_simulation():
    class Counting(FakeWorld):
        scans = markers = 0

        def range_scan(self, *a, **k):
            self.scans += 1
            return super().range_scan(*a, **k)

        def range_rays(self, *a, **k):
            self.scans += 1
            return super().range_rays(*a, **k)

        def visible_markers(self, *a, **k):
            self.markers += 1
            return super().visible_markers(*a, **k)

    w = Counting(radius=3.0)
    laser, sonar, cam = LaserSensor(), SonarSensor(lazy=False), BlobCamera()
    laser.reset(rng(0))
    a = laser.read(w)
    b = laser.read(w)                                  # same pose: no new scan, fresh noise
    assert w.scans == 1 and not np.array_equal(a.ranges, b.ranges)
    assert np.abs(a.ranges - b.ranges).max() < 0.1
    sonar.read(w), sonar.read(w)
    cam.read(w), cam.read(w)
    assert w.scans == 1 + 1 and w.markers == 1
    w.set_pose(0.5, 0.0, 0.0)                          # moved: query again
    laser.read(w), sonar.read(w), cam.read(w)
    assert w.scans == 2 + 2 and w.markers == 2
    off = LaserSensor(reuse_when_still=False)
    off.read(w), off.read(w)
    assert w.scans == 2 + 2 + 2
    # worlds that are not Simulations are always queried
    seg = SegmentWorld(box(-1, -1, 1, 1))
    laser.read(seg), laser.read(seg)
    assert seg.scans == 2
