"""The sixteen antibodies of Table 2: their commands."""
from __future__ import annotations

import math

import numpy as np
import pytest

from arbiter_core import ArbiterInputError, get_registry
from arbiter_core.testing import FakeWorld, check_antibody
from arbiter_pioneer import ANTIBODIES, PIONEER3DX, TABLE2
from arbiter_pioneer.antibodies import TrackBlobs, WanderMax, WanderMin, turn_law
from arbiter_pioneer.camera import Blob, BlobView
from arbiter_pioneer.laser import LaserScan

DEG = math.pi / 180
M = 2.0

#: Table 2 verbatim: (angular deg/s, linear m/s) of the fixed antibodies.
FIXED = {0: (-90, -0.15), 1: (-15, 0.06), 2: (15, 0.06), 3: (0, M / 2), 4: (15, M / 2), 5: (-15, M / 2),
         6: (-35, 0.06), 7: (35, 0.06), 8: (35, M / 2), 9: (-35, M / 2), 10: (90, -0.15),
         14: (-25, -0.15), 15: (25, -0.15)}


def scan_with(deg_min=None, zmin=0.4, deg_max=None):
    r = np.full(181, 3.0)
    if deg_min is not None:
        r[deg_min + 90] = zmin
    if deg_max is not None:
        r[deg_max + 90] = 8.0
    return LaserScan.synthetic(r)


def test_robot_lists_the_antibodies_in_table_2_order():
    names = ["reverse-spin-1", "slow-right-15", "slow-left-15", "fast-centre", "fast-left-15", "fast-right-15",
             "slow-right-35", "slow-left-35", "fast-left-35", "fast-right-35", "reverse-spin-2", "wander-max",
             "wander-min", "track-blobs", "reverse-1", "reverse-2"]
    assert list(PIONEER3DX.antibodies) == names
    assert [c.name for c in ANTIBODIES] == names
    spec = get_registry().get("robot", "pioneer3dx")
    assert spec.radius == 0.25 and spec.delta == 0.5 and spec.antibodies == tuple(names)


@pytest.mark.parametrize("index", sorted(FIXED))
def test_fixed_antibodies_command_table_2(index):
    ab = get_registry().create("antibody", PIONEER3DX.antibodies[index])
    assert ab.needs == ()
    ang, lin = FIXED[index]
    v, w = ab.command({})
    assert v == pytest.approx(lin)
    assert w == pytest.approx(ang * DEG)


def test_fixed_antibodies_are_configurable():
    ab = get_registry().create("antibody", "fast-left-35", max_speed=1.0)
    assert ab.command({}) == pytest.approx((0.5, 35 * DEG))
    ab = get_registry().create("antibody", "slow-left-15", angular=20, linear=0.1)
    assert ab.command({}) == pytest.approx((0.1, 20 * DEG))
    with pytest.raises(ArbiterInputError, match="unknown parameter"):
        get_registry().create("antibody", "fast-centre", speed=3)
    with pytest.raises(ArbiterInputError, match="max_speed"):
        get_registry().create("antibody", "fast-centre", max_speed=0)


def test_turn_law_is_proportional_and_saturates_at_90_degrees_per_second():
    assert turn_law(10 * DEG, 2.0, 90 * DEG) == pytest.approx(20 * DEG)
    assert turn_law(-30 * DEG, 2.0, 90 * DEG) == pytest.approx(-60 * DEG)
    assert turn_law(60 * DEG, 2.0, 90 * DEG) == pytest.approx(90 * DEG)
    assert turn_law(-170 * DEG, 2.0, 90 * DEG) == pytest.approx(-90 * DEG)


def test_wander_max_turns_toward_z_max_at_full_speed():
    ab = WanderMax()
    assert ab.needs == ("laser",)
    v, w = ab.command({"laser": scan_with(deg_max=20)})
    assert v == M and w == pytest.approx(40 * DEG)
    v, w = ab.command({"laser": scan_with(deg_max=-70)})
    assert w == pytest.approx(-90 * DEG)
    v, w = ab.command({"laser": scan_with(deg_max=0)})
    assert w == pytest.approx(0.0)
    ab = WanderMax(gain=1.0, max_turn=45, speed=0.5)
    v, w = ab.command({"laser": scan_with(deg_max=20)})
    assert v == M / 2 and w == pytest.approx(20 * DEG)
    assert ab.command({"laser": scan_with(deg_max=80)})[1] == pytest.approx(45 * DEG)


def test_wander_min_turns_away_from_z_min_at_half_speed():
    ab = WanderMin()
    assert ab.needs == ("laser",)
    v, w = ab.command({"laser": scan_with(deg_min=30)})     # object front-left: turn right
    assert v == M / 2 and w == pytest.approx(-90 * DEG)
    assert ab.command({"laser": scan_with(deg_min=-60)})[1] == pytest.approx(90 * DEG)   # right: turn left
    assert ab.command({"laser": scan_with(deg_min=0)})[1] == pytest.approx(-90 * DEG)    # ahead: right
    # with a small gain the turn is proportional to the angle away: 180 - 80 = 100 degrees
    gentle = WanderMin(gain=0.5, max_turn=180)
    assert gentle.command({"laser": scan_with(deg_min=80)})[1] == pytest.approx(-50 * DEG)


def test_track_blobs_turns_toward_the_marker():
    ab = TrackBlobs()
    assert ab.needs == ("camera",)
    big, small = Blob(0, 10 * DEG, 100.0, 2.0), Blob(1, -20 * DEG, 10.0, 6.0)
    v, w = ab.command({"camera": BlobView((big, small))})
    assert v == M and w == pytest.approx(20 * DEG)
    assert ab.command({"camera": BlobView((Blob(0, -50 * DEG, 5.0, 3.0),))})[1] == pytest.approx(-90 * DEG)
    assert ab.command({"camera": BlobView()}) == (M, 0.0)       # nothing in view: straight ahead


def test_reactive_antibodies_with_renamed_sensors():
    ab = WanderMax(sensor="front_laser")
    assert ab.needs == ("front_laser",)
    assert WanderMax.needs == ("laser",)
    with pytest.raises(ArbiterInputError, match="front_laser"):
        ab.command({"laser": scan_with(deg_max=0)})


@pytest.mark.parametrize("name", [r[0] for r in TABLE2])
def test_antibody_conformance(name):
    check_antibody(name, "pioneer3dx", world=FakeWorld(), max_examples=5)
