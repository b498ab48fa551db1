"""The stall and marker success rules the network readings study varies: ``stall_rule:
moved_clear`` and ``marker_rule: marker_approach``, beside the defaults they replace."""
from __future__ import annotations

import math

import pytest

from arbiter_core import ArbiterInputError, IterationOutcome
from arbiter_pioneer import PioneerReinforcer
from arbiter_pioneer.camera import Blob, BlobView

from test_rl_rules import FAILURE, SUCCESS, out, rd, score


def seen(readings, *blobs):
    return {**readings, "camera": BlobView(tuple(blobs))}


def test_the_defaults_are_unchanged():
    rf = PioneerReinforcer()
    assert [rf.rule_of(a)[0] for a in (5, 6, 7)] == ["moved", "moved", "marker_progress"]


def test_moved_clear_asks_for_a_move_and_no_object_afterwards():
    rf = PioneerReinforcer(stall_rule="moved_clear")
    assert rf.rule_of(5) == ("moved_clear", {"stall_distance": 0.01, "object_distance": 0.55})
    assert rf.rule_of(6)[0] == "moved_clear"
    for d in (5, 6):
        assert score(rf, d, rd(zmin=0.3, odo=0.0), rd(zmin=0.6, odo=0.05)) == SUCCESS
        assert score(rf, d, rd(zmin=0.3, odo=0.0), rd(zmin=0.5, odo=0.05)) == FAILURE   # moved, still an object
        assert score(rf, d, rd(zmin=0.6, odo=0.0), rd(zmin=0.6, odo=0.005)) == FAILURE  # did not move
        assert score(PioneerReinforcer(), d, rd(zmin=0.3, odo=0.0), rd(zmin=0.5, odo=0.05)) == SUCCESS  # moved


def test_marker_approach_asks_for_growth_and_no_turn_away():
    rf = PioneerReinforcer(marker_rule="marker_approach")
    base = PioneerReinforcer()
    before = seen(rd(), Blob(2, math.radians(10), 40.0, 3.0))
    cases = {  # (bearing deg, area) after -> (marker_approach, marker_progress)
        (5, 50.0): (SUCCESS, SUCCESS),     # nearer and more centred
        (10, 50.0): (SUCCESS, SUCCESS),    # nearer, same bearing
        (15, 50.0): (FAILURE, SUCCESS),    # nearer but turning away
        (5, 40.0): (FAILURE, SUCCESS),     # only facing it better
        (-12, 30.0): (FAILURE, FAILURE),
    }
    for (deg, area), (approach, progress) in cases.items():
        after = seen(rd(), Blob(2, math.radians(deg), area, 2.5))
        assert score(rf, 7, before, after) == approach, (deg, area)
        assert score(base, 7, before, after) == progress, (deg, area)
    other = seen(rd(), Blob(3, 0.0, 90.0, 1.0))                        # a different marker
    assert score(rf, 7, before, other) == FAILURE
    crossed = IterationOutcome(13, False, 1, 0.5, 0.5)
    assert score(rf, 7, before, seen(rd()), crossed) == SUCCESS         # crossing a door always counts


@pytest.mark.parametrize("kw, message", [
    ({"stall_rule": "movd"}, r"^stall_rule: .*did you mean 'moved'"),
    ({"marker_rule": "marker"}, r"^marker_rule: "),
    ({"stall_rule": "grew"}, r"^stall_rule: "),
])
def test_a_wrong_shorthand_is_a_one_line_error(kw, message):
    with pytest.raises(ArbiterInputError, match=message):
        PioneerReinforcer(**kw)
