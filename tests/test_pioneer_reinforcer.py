"""The RL success rules on scripted before/after readings."""
from __future__ import annotations

import numpy as np
import pytest

from arbiter_core import ArbiterInputError, IterationOutcome, Presentation
from arbiter_core.testing import FakeWorld, check_reinforcer
from arbiter_pioneer import PioneerReinforcer
from arbiter_pioneer.camera import Blob, BlobView
from arbiter_pioneer.laser import LaserScan
from arbiter_pioneer.odometry import Odometry
from arbiter_pioneer.sonar import SonarScan


def rd(zmin=1.0, zav=None, odo=0.0, blobs=()):
    r = np.full(181, 3.0 if zav is None else zav)
    r[90] = zmin
    return {"laser": LaserScan.synthetic(r), "sonar": SonarScan.synthetic([5.0] * 8),
            "odometry": Odometry(odo), "camera": BlobView(tuple(blobs))}


def out(chosen=3, collided=False, doors=0, distance=None):
    return IterationOutcome(chosen, collided, doors, 0.0 if distance is None else distance, 0.5)


def score(dominant, before, after, outcome=None, rf=None, presenting=None):
    rf = rf or PioneerReinforcer()
    pres = Presentation(presenting or {dominant}, dominant)
    return rf.score(before, after, pres, outcome or out())


@pytest.mark.parametrize("d", [0, 1, 2])
def test_objects_succeed_when_z_min_grew(d):
    assert score(d, rd(zmin=0.4), rd(zmin=0.5)) == 0.1
    assert score(d, rd(zmin=0.4), rd(zmin=0.3)) == -0.1
    assert score(d, rd(zmin=0.4), rd(zmin=0.4)) == -0.1


def test_open_space_succeeds_when_moved_forward_three_quarters_of_a_metre():
    # reading A, the default since the readings study (the first reading asked for 0.25 m)
    assert score(3, rd(odo=1.0), rd(odo=1.8), out(chosen=3)) == 0.1
    assert score(3, rd(odo=1.0), rd(odo=1.7), out(chosen=3)) == -0.1
    assert score(3, rd(odo=1.0), rd(odo=1.3), out(chosen=3)) == -0.1
    first = PioneerReinforcer(forward_distance=0.25)
    assert score(3, rd(odo=1.0), rd(odo=1.3), out(chosen=3), rf=first) == 0.1
    # the same distance backwards is no success
    for reverse in (0, 10, 14, 15):
        assert score(3, rd(odo=1.0), rd(odo=1.8), out(chosen=reverse)) == -0.1


def test_close_space_succeeds_when_z_av_grew():
    assert score(4, rd(zav=0.3), rd(zav=0.35)) == 0.1
    assert score(4, rd(zav=0.3), rd(zav=0.25)) == -0.1


@pytest.mark.parametrize("d", [5, 6])
def test_stalls_succeed_when_no_longer_stalled(d):
    assert score(d, rd(odo=2.0), rd(odo=2.05)) == 0.1
    assert score(d, rd(odo=2.0), rd(odo=2.005)) == -0.1


def test_marker_rules():
    m0 = Blob(0, 0.3, 40.0, 3.0)
    grown = Blob(0, 0.35, 60.0, 2.5)
    centred = Blob(0, -0.1, 30.0, 3.0)
    worse = Blob(0, 0.4, 30.0, 3.2)
    assert score(7, rd(blobs=[m0]), rd(blobs=[grown])) == 0.1
    assert score(7, rd(blobs=[m0]), rd(blobs=[centred])) == 0.1
    assert score(7, rd(blobs=[m0]), rd(blobs=[worse])) == -0.1
    assert score(7, rd(blobs=[m0]), rd()) == -0.1                                    # lost it
    assert score(7, rd(blobs=[m0]), rd(blobs=[Blob(1, 0.0, 90.0, 1.0)])) == -0.1     # another marker
    assert score(7, rd(blobs=[m0]), rd(), out(doors=1)) == 0.1                       # went through the door


def test_collision_doubles_the_penalty_and_is_never_a_success():
    assert score(1, rd(zmin=0.4), rd(zmin=0.3), out(collided=True)) == pytest.approx(-0.2)
    assert score(1, rd(zmin=0.4), rd(zmin=0.5), out(collided=True)) == pytest.approx(-0.2)
    lenient = PioneerReinforcer(collision_fails=False)
    assert score(1, rd(zmin=0.4), rd(zmin=0.5), out(collided=True), rf=lenient) == 0.1
    assert score(1, rd(zmin=0.4), rd(zmin=0.3), out(collided=True), rf=lenient) == pytest.approx(-0.2)


def test_scores_are_configurable():
    rf = PioneerReinforcer(success=0.3, failure=-0.05, collision_factor=3, forward_distance=0.1,
                           min_growth=0.2)
    assert score(3, rd(odo=0), rd(odo=0.15), rf=rf) == 0.3
    assert score(0, rd(zmin=0.4), rd(zmin=0.5), rf=rf) == -0.05      # grew, but by less than min_growth
    assert score(0, rd(zmin=0.4), rd(zmin=0.5), out(collided=True), rf=rf) == pytest.approx(-0.15)


def test_distance_falls_back_to_the_outcome_without_odometry():
    before, after = rd(), rd()
    del before["odometry"], after["odometry"]
    assert score(5, before, after, out(distance=0.2)) == 0.1


def test_only_the_dominant_antigen_counts():
    # object centre dominant with open space also presenting: judged by Z_min only
    assert score(1, rd(zmin=0.4, odo=0), rd(zmin=0.45, odo=0.0), presenting={1, 3}) == 0.1


def test_bad_parameters():
    with pytest.raises(ArbiterInputError, match="collision_factor"):
        PioneerReinforcer(collision_factor=-1)
    with pytest.raises(ArbiterInputError, match="reverse_antibodies"):
        PioneerReinforcer(reverse_antibodies=["x"])
    with pytest.raises(ArbiterInputError, match="laser"):
        PioneerReinforcer().score({}, {}, Presentation({0}, 0), out())


def test_reinforcer_conformance():
    check_reinforcer("pioneer-rl", "pioneer3dx", world=FakeWorld(), max_examples=10)
