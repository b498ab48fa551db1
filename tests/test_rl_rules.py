"""The named RL success rules of pioneer-rl (object_rule, open_rule) on scripted readings."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from arbiter_core import ArbiterInputError, IterationOutcome, Presentation
from arbiter_core.experiments import ConfigError
from arbiter_core.experiments import load_experiment
from arbiter_core.testing import FakeWorld, check_reinforcer
from arbiter_pioneer import PioneerReinforcer
from arbiter_pioneer.camera import BlobView
from arbiter_pioneer.laser import LaserScan
from arbiter_pioneer.odometry import Odometry
from arbiter_pioneer.reinforcer import OBJECT_RULES, OPEN_RULES
from arbiter_pioneer.sonar import SonarScan

SUCCESS, FAILURE = 0.1, -0.1


def rd(zmin=1.0, zav=3.0, odo=0.0):
    """Readings with Z_min = ``zmin`` (one ray) and every other ray at ``zav``."""
    r = np.full(181, zav)
    r[90] = zmin
    return {"laser": LaserScan.synthetic(r), "sonar": SonarScan.synthetic([5.0] * 8),
            "odometry": Odometry(odo), "camera": BlobView(())}


def out(chosen=3, collided=False):
    return IterationOutcome(chosen, collided, 0, 0.0, 0.5)


def score(rf, dominant, before, after, outcome=None):
    return rf.score(before, after, Presentation({dominant}, dominant), outcome or out())


def first_reading(**params):
    """pioneer-rl at the first reading's open-space threshold (0.25 m), which these rule tests
    were written for; each test sets the rule it checks."""
    return PioneerReinforcer(**{"forward_distance": 0.25, "object_rule": "grew", **params})


def test_the_defaults_are_the_chosen_reading():
    # the readings study (examples/rl-readings.yaml): reading B for objects, reading A (0.75 m) for open space
    rf = PioneerReinforcer()
    assert (rf.object_rule, rf.open_rule, rf.collision_fails) == ("grew_reverse_centre_only", "distance", True)
    assert rf.rule_of(3) == ("distance", {"forward_distance": 0.75})
    assert OBJECT_RULES[0] == "grew" and OPEN_RULES[0] == rf.open_rule


# -- object_rule (antigens 0-2) ---------------------------------------------------------------------

@pytest.mark.parametrize("d", [0, 1, 2])
def test_grew(d):
    rf = first_reading(object_rule="grew")
    assert score(rf, d, rd(zmin=0.30), rd(zmin=0.31)) == SUCCESS
    assert score(rf, d, rd(zmin=0.30), rd(zmin=0.30)) == FAILURE
    assert score(rf, d, rd(zmin=0.30), rd(zmin=0.29)) == FAILURE
    assert score(rf, d, rd(zmin=0.30), rd(zmin=0.40), out(chosen=0)) == SUCCESS   # reversing counts


@pytest.mark.parametrize("d", [0, 1, 2])
def test_grew_not_reversing(d):
    rf = first_reading(object_rule="grew_not_reversing")
    assert score(rf, d, rd(zmin=0.30), rd(zmin=0.40), out(chosen=5)) == SUCCESS
    assert score(rf, d, rd(zmin=0.30), rd(zmin=0.25), out(chosen=5)) == FAILURE
    for reverse in (0, 10, 14, 15):
        assert score(rf, d, rd(zmin=0.30), rd(zmin=0.40), out(chosen=reverse)) == FAILURE
    # the reverse antibodies are a parameter
    custom = first_reading(object_rule="grew_not_reversing", reverse_antibodies=[5])
    assert score(custom, d, rd(zmin=0.30), rd(zmin=0.40), out(chosen=0)) == SUCCESS
    assert score(custom, d, rd(zmin=0.30), rd(zmin=0.40), out(chosen=5)) == FAILURE


@pytest.mark.parametrize("d", [0, 1, 2])
def test_grew_by_margin(d):
    rf = first_reading(object_rule="grew_by_margin")           # margin 0.05 m
    assert score(rf, d, rd(zmin=0.30), rd(zmin=0.36)) == SUCCESS
    assert score(rf, d, rd(zmin=0.30), rd(zmin=0.34)) == FAILURE   # grew, by less than the margin
    assert score(rf, d, rd(zmin=0.25), rd(zmin=0.30)) == FAILURE   # exactly the margin is not more
    wide = first_reading(object_rule="grew_by_margin", margin=0.2)
    assert score(wide, d, rd(zmin=0.30), rd(zmin=0.45)) == FAILURE
    assert score(wide, d, rd(zmin=0.30), rd(zmin=0.55)) == SUCCESS
    # min_growth belongs to the other rules: the margin alone decides here
    mixed = first_reading(object_rule="grew_by_margin", margin=0.0, min_growth=1.0)
    assert score(mixed, d, rd(zmin=0.30), rd(zmin=0.31)) == SUCCESS


@pytest.mark.parametrize("d", [0, 1, 2])
def test_cleared(d):
    rf = first_reading(object_rule="cleared")
    assert score(rf, d, rd(zmin=0.50), rd(zmin=0.55)) == SUCCESS   # Table 1: an object is < 0.55 m
    assert score(rf, d, rd(zmin=0.20), rd(zmin=0.54)) == FAILURE   # grew a lot, still an object
    assert score(rf, d, rd(zmin=0.54), rd(zmin=0.60)) == SUCCESS
    assert score(rf, d, rd(zmin=0.80), rd(zmin=0.70)) == SUCCESS   # shrank, but no object any more
    near = first_reading(object_rule="cleared", object_distance=1.0)
    assert score(near, d, rd(zmin=0.50), rd(zmin=0.90)) == FAILURE


# -- open_rule (antigen 3) -------------------------------------------------------------------------

def test_distance():
    rf = first_reading(open_rule="distance")
    assert score(rf, 3, rd(odo=1.0), rd(odo=1.25)) == SUCCESS
    assert score(rf, 3, rd(odo=1.0), rd(odo=1.2)) == FAILURE
    assert score(rf, 3, rd(odo=1.0), rd(odo=1.5), out(chosen=14)) == FAILURE       # backwards
    assert score(rf, 3, rd(odo=1.0), rd(zmin=0.2, odo=1.5)) == SUCCESS             # ends near a wall


def test_distance_no_object():
    rf = first_reading(open_rule="distance_no_object")
    assert score(rf, 3, rd(odo=1.0), rd(zmin=0.55, odo=1.5)) == SUCCESS
    assert score(rf, 3, rd(odo=1.0), rd(zmin=0.54, odo=1.5)) == FAILURE            # an object ahead now
    assert score(rf, 3, rd(odo=1.0), rd(zmin=2.0, odo=1.1)) == FAILURE             # too short
    assert score(rf, 3, rd(odo=1.0), rd(zmin=2.0, odo=1.5), out(chosen=0)) == FAILURE  # backwards


def test_distance_zav():
    rf = first_reading(open_rule="distance_zav")
    assert score(rf, 3, rd(zav=2.0, odo=0.0), rd(zav=2.5, odo=0.5)) == SUCCESS
    assert score(rf, 3, rd(zav=2.0, odo=0.0), rd(zav=2.0, odo=0.5)) == SUCCESS     # did not shrink
    assert score(rf, 3, rd(zav=2.0, odo=0.0), rd(zav=1.9, odo=0.5)) == FAILURE     # heading into a narrowing
    assert score(rf, 3, rd(zav=2.0, odo=0.0), rd(zav=3.0, odo=0.1)) == FAILURE     # too short


@pytest.mark.parametrize("rule", OPEN_RULES)
def test_open_rules_leave_the_object_antigens_alone(rule):
    # an open rule changes only antigen 3: objects still go by Z_min grew
    rf = first_reading(open_rule=rule)
    assert score(rf, 0, rd(zmin=0.30), rd(zmin=0.31)) == SUCCESS
    assert score(rf, 0, rd(zmin=0.30), rd(zmin=0.29)) == FAILURE


@pytest.mark.parametrize("rule", OBJECT_RULES)
def test_object_rules_leave_open_space_alone(rule):
    rf = first_reading(object_rule=rule)
    assert score(rf, 3, rd(zmin=0.2, odo=0.0), rd(zmin=0.1, odo=0.5)) == SUCCESS
    assert score(rf, 4, rd(zav=0.3), rd(zav=0.35)) == SUCCESS


@pytest.mark.parametrize("object_rule", OBJECT_RULES)
@pytest.mark.parametrize("open_rule", OPEN_RULES)
def test_a_collision_fails_under_every_rule(object_rule, open_rule):
    rf = first_reading(object_rule=object_rule, open_rule=open_rule)
    good_object = (rd(zmin=0.30), rd(zmin=1.0))
    good_open = (rd(zav=2.0, odo=0.0), rd(zav=2.5, odo=0.5))
    assert score(rf, 0, *good_object) == SUCCESS and score(rf, 3, *good_open) == SUCCESS
    assert score(rf, 0, *good_object, out(collided=True)) == pytest.approx(-0.2)
    assert score(rf, 3, *good_open, out(collided=True)) == pytest.approx(-0.2)
    lenient = first_reading(object_rule=object_rule, open_rule=open_rule, collision_fails=False)
    assert score(lenient, 0, *good_object, out(collided=True)) == SUCCESS


# -- bad names, conformance, YAML -----------------------------------------------------------------------

def test_unknown_rules_list_the_choices():
    with pytest.raises(ArbiterInputError,
                       match=r"^object_rule: expected one of grew, grew_not_reversing, grew_by_margin, "
                             r"cleared, grew_reverse_centre_only, got 'shrank'$"):
        first_reading(object_rule="shrank")
    with pytest.raises(ArbiterInputError,
                       match=r"^open_rule: expected one of distance, distance_no_object, distance_zav, got 3$"):
        first_reading(open_rule=3)
    with pytest.raises(ArbiterInputError, match="^margin: expected a number >= 0"):
        first_reading(margin=-0.1)


@pytest.mark.parametrize("object_rule, open_rule", [("grew_not_reversing", "distance_no_object"),
                                                    ("grew_by_margin", "distance_zav"),
                                                    ("cleared", "distance")])
def test_reinforcer_conformance_under_each_rule(object_rule, open_rule):
    check_reinforcer("pioneer-rl", "pioneer3dx", world=FakeWorld(), max_examples=5,
                     params={"object_rule": object_rule, "open_rule": open_rule})


CONFIG = """\
components:
  pioneer-rl: {object_rule: RULE, margin: 0.1}
systems:
  I_D: {arbiter: idiotypic}
stages:
  - {name: m1, world: M1, systems: [I_D], runs: {D1: 1}}
robot: pioneer3dx
"""


def test_rules_are_chosen_in_the_experiment_file(tmp_path: Path):
    cfg = tmp_path / "rules.yaml"
    cfg.write_text(CONFIG.replace("RULE", "grew_by_margin"), encoding="utf-8")
    assert load_experiment(cfg).components["pioneer-rl"] == {"object_rule": "grew_by_margin", "margin": 0.1}
    cfg.write_text(CONFIG.replace("RULE", "grown"), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_experiment(cfg)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{cfg}:2:")
    assert ("object_rule: expected one of grew, grew_not_reversing, grew_by_margin, cleared, "
            "grew_reverse_centre_only, got 'grown'; did you mean 'grew'?") in message
