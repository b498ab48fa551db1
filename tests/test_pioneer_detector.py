"""Table 1's antigen detector on synthetic readings."""
from __future__ import annotations

import math

import numpy as np
import pytest

from arbiter_core import ArbiterInputError
from arbiter_core.testing import FakeWorld, check_detector
from arbiter_pioneer import ANTIGENS, PRIORITIES, PioneerDetector
from arbiter_pioneer.camera import Blob, BlobView
from arbiter_pioneer.laser import LaserScan
from arbiter_pioneer.odometry import Odometry
from arbiter_pioneer.sonar import SonarScan


def readings(ranges=None, *, odo=0.0, sonar=5.0, blobs=()):
    r = np.full(181, 3.0) if ranges is None else np.asarray(ranges, dtype=float)
    return {"laser": LaserScan.synthetic(r), "sonar": SonarScan.synthetic(np.full(8, sonar)),
            "odometry": Odometry(odo), "camera": BlobView(tuple(blobs))}


def with_min(deg, value=0.4, base=3.0):
    r = np.full(181, base)
    r[deg + 90] = value
    return r


def detect_after_move(det, moved, **kw):
    """Detect twice: the second iteration sees the robot having moved ``moved`` metres."""
    det.reset()
    det.detect(readings(odo=10.0, **kw))
    return det.detect(readings(odo=10.0 + moved, **kw))


def test_antigen_table():
    assert len(ANTIGENS) == 8
    assert PRIORITIES == (2, 2, 2, 0, 3, 4, 5, 1)
    assert PioneerDetector.stall_antigens == {5, 6}


@pytest.mark.parametrize("deg, antigen", [(90, 0), (60, 0), (45, 0), (30, 0), (29, 1), (0, 1), (-29, 1),
                                          (-30, 2), (-60, 2), (-90, 2)])
def test_object_left_centre_right(deg, antigen):
    det = PioneerDetector()
    p = det.detect(readings(with_min(deg)))
    assert p.presenting == {antigen, 3}
    assert p.dominant == antigen


def test_object_needs_z_min_below_0_55():
    det = PioneerDetector()
    assert det.detect(readings(with_min(0, 0.549))).presenting == {1, 3}
    det.reset()
    assert det.detect(readings(with_min(0, 0.55))).presenting == {3}


def test_z_av_threshold():
    det = PioneerDetector()
    # all samples equal: Z_min is the first (rightmost) sample, so the object is on the right
    assert det.detect(readings(np.full(181, 0.46))).presenting == {2, 3}
    det.reset()
    p = det.detect(readings(np.full(181, 0.44)))
    assert 4 in p.presenting and 3 not in p.presenting
    assert p.dominant == 4                                  # priority 3 beats object (2)


def test_first_iteration_is_never_stalled():
    det = PioneerDetector()
    assert 5 not in det.detect(readings(odo=0.0)).presenting
    assert det.last_moved is None
    assert 5 in PioneerDetector(first_iteration_stalled=True).detect(readings()).presenting


def test_stalled_when_moved_less_than_1_cm():
    det = PioneerDetector()
    p = detect_after_move(det, 0.009)
    assert p.presenting == {3, 5} and p.dominant == 5
    assert det.last_moved == pytest.approx(0.009)
    assert 5 not in detect_after_move(det, 0.011).presenting


def test_blocked_behind_when_stalled_and_rear_close():
    det = PioneerDetector()
    p = detect_after_move(det, 0.0, sonar=0.3)
    assert p.presenting == {3, 5, 6} and p.dominant == 6
    # close behind but moving: neither
    assert detect_after_move(det, 0.5, sonar=0.3).presenting == {3}
    # stalled with free space behind: only 5
    assert detect_after_move(det, 0.0, sonar=0.36).presenting == {3, 5}


def test_marker_seen():
    det = PioneerDetector()
    p = det.detect(readings(blobs=[Blob(0, 0.1, 50.0, 3.0)]))
    assert p.presenting == {3, 7} and p.dominant == 7   # marker (1) beats open space (0)
    det.reset()
    p = det.detect(readings(with_min(0), blobs=[Blob(0, 0.1, 50.0, 3.0)]))
    assert p.dominant == 1                              # object (2) beats marker (1)


def test_priorities_decide_the_dominant_antigen():
    det = PioneerDetector()
    det.detect(readings(odo=1.0))
    p = det.detect(readings(with_min(-45, 0.2, base=0.4), odo=1.0, sonar=0.2, blobs=[Blob(1, 0, 9, 1)]))
    assert p.presenting == {2, 4, 5, 6, 7} and p.dominant == 6
    custom = PioneerDetector(priorities=(9, 2, 2, 0, 3, 4, 5, 1))
    custom.detect(readings(odo=1.0))
    assert custom.detect(readings(with_min(60), odo=1.0)).dominant == 0


def test_thresholds_are_configurable():
    det = PioneerDetector(object_distance=1.0, zav_threshold=4.0, stall_distance=0.5, blocked_distance=1.0)
    det.detect(readings(odo=0.0))
    p = det.detect(readings(with_min(0, 0.9), odo=0.4, sonar=0.9))
    assert p.presenting == {1, 4, 5, 6}


def test_mirrored_sector_convention():
    det = PioneerDetector(left_first=False)
    # with sectors numbered from the right a left object (+60) is still antigen 0
    from arbiter_pioneer.laser import LaserGeometry
    r = with_min(60)
    scan = LaserScan(r, LaserGeometry(np.radians(np.arange(-90, 91)), 8.0, left_first=False))
    assert scan.r_min == 6
    p = det.detect({"laser": scan, "odometry": Odometry(0), "sonar": SonarScan.synthetic([5] * 8),
                    "camera": BlobView()})
    assert 0 in p.presenting


def test_optional_sensors_and_missing_readings():
    det = PioneerDetector(sonar=None, camera=None)
    det.detect({"laser": LaserScan.synthetic(np.full(181, 3.0)), "odometry": Odometry(0)})
    p = det.detect({"laser": LaserScan.synthetic(np.full(181, 3.0)), "odometry": Odometry(0)})
    assert p.presenting == {3, 5}
    with pytest.raises(ArbiterInputError, match="odometry"):
        PioneerDetector().detect({"laser": LaserScan.synthetic(np.full(181, 3.0))})
    with pytest.raises(ArbiterInputError, match="priorities"):
        PioneerDetector(priorities=(1, 2))
    with pytest.raises(ArbiterInputError, match="object_distance"):
        PioneerDetector(object_distance=-1)


def test_detector_conformance():
    check_detector("pioneer-antigens", "pioneer3dx", world=FakeWorld(), max_examples=10)


def test_detector_on_a_scan_of_the_fake_world():
    from arbiter_core import get_registry
    reg = get_registry()
    w = FakeWorld(radius=3.0)
    w.set_pose(2.6, 0.0, 0.0)                 # 0.4 m from the wall (0.25 from the laser), facing it
    sensors = {n: reg.create("sensor", n) for n in ("laser", "sonar", "camera", "odometry")}
    for s in sensors.values():
        s.reset(np.random.default_rng(0))
    p = PioneerDetector().detect({n: s.read(w) for n, s in sensors.items()})
    assert 1 in p.presenting and 7 in p.presenting    # wall dead ahead, marker 0 on it
    assert math.isclose(sensors["laser"].read(w).z_min, 0.25, abs_tol=0.05)
