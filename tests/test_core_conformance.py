"""The conformance kit (arbiter_core.testing): every registered component is run through it,
and each check is shown to catch the violations it promises to catch, with a clear message."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

import arbiter_core as ac
from arbiter_core.protocols import MarkerCamera, Odometer, RangeScanner, Simulation
from arbiter_core.testing import (FakeWorld, ScriptedReinforcer, check_antibody, check_arbiter,
                                  check_detector, check_reinforcer, check_sensor, networks, poses,
                                  presentations, same, scenarios)

# -- every registered component --------------------------------------------------------------------

try:
    REGISTRY = ac.get_registry()
    REGISTRY_ERROR = None
except Exception as exc:  # noqa: BLE001 - reported by test_registry_builds
    REGISTRY, REGISTRY_ERROR = None, exc


def names(kind):
    return REGISTRY.names(kind) if REGISTRY is not None else []


def robot_with(kind, name):
    """A registered robot using component ``name`` of ``kind`` (None if none does)."""
    for spec in (REGISTRY.get("robot", r) for r in REGISTRY.names("robot")):
        used = {"antibody": spec.antibodies, "detector": (spec.detector,), "reinforcer": (spec.reinforcer,),
                "sensor": spec.sensors}[kind]
        if name in used:
            return spec
    return None


def test_registry_builds():
    assert REGISTRY_ERROR is None, f"the process-wide registry does not build: {REGISTRY_ERROR!r}"
    assert "idiotypic" in names("arbiter")


@pytest.mark.parametrize("name", names("arbiter"))
def test_registered_arbiter_conforms(name):
    check_arbiter(name, max_examples=20)


@pytest.mark.parametrize("name", names("arbiter"))
def test_registered_arbiter_conforms_at_the_papers_size(name):
    check_arbiter(name, n=16, l=8, max_examples=10)


@pytest.mark.parametrize("name", names("sensor"))
def test_registered_sensor_conforms(name):
    check_sensor(name, max_examples=15)


@pytest.mark.parametrize("name", names("antibody"))
def test_registered_antibody_conforms(name):
    check_antibody(name, robot_with("antibody", name), max_examples=10)


@pytest.mark.parametrize("name", names("detector"))
def test_registered_detector_conforms(name):
    check_detector(name, robot_with("detector", name), max_examples=15)


@pytest.mark.parametrize("name", names("reinforcer"))
def test_registered_reinforcer_conforms(name):
    check_reinforcer(name, robot_with("reinforcer", name), max_examples=15)


def test_the_kit_accepts_classes_and_instances():
    from arbiter_idiotypic import IdiotypicArbiter
    check_arbiter(IdiotypicArbiter, params={"b": 40.0, "k1": 0.6}, max_examples=10)
    check_arbiter(IdiotypicArbiter(b=160.0), max_examples=10)
    with pytest.raises(ac.ArbiterInputError, match="params"):
        check_arbiter(IdiotypicArbiter(), params={"b": 1.0})
    with pytest.raises(ac.UnknownComponentError, match="did you mean 'idiotypic'"):
        check_arbiter("idiotipic")


# -- broken components: each check must catch them ----------------------------------------------

#: the negative tests need the failure, not the shrunk example: skip shrinking (much faster)
NO_SHRINK = settings(phases=[Phase.explicit, Phase.generate])


def alpha_of(network, presentation):
    return int(np.argmax(ac.strength_of_match(network.paratope, presentation)))


class GoodArbiter(ac.Arbiter):
    name = "good"

    def choose(self, network, match, rng=None):
        return ac.Selection(match.alpha, match.alpha)


def broken(name, select, **attrs):
    """An arbiter whose choice is ``select(self, network, presentation, rng)``."""
    def choose(self, network, match, rng=None):
        return select(self, network, match.presentation, rng)
    return type(name, (ac.Arbiter,), {"name": name.lower(), "choose": choose, **attrs})


BROKEN_ARBITERS = {
    "numpy-int": (broken("NumpyInt", lambda self, net, pres, rng: ac.Selection(
        np.int64(alpha_of(net, pres)), alpha_of(net, pres))), "must be a Python int"),
    "not-a-selection": (broken("Tuple", lambda self, net, pres, rng: (0, 0)), "expected a Selection"),
    "out-of-range": (broken("Range", lambda self, net, pres, rng: ac.Selection(
        alpha_of(net, pres), net.n_antibodies)), "out of range"),
    "wrong-alpha": (broken("Argmin", lambda self, net, pres, rng: ac.Selection(
        int(np.argmin(ac.strength_of_match(net.paratope, pres))), 0)), "not an argmax of S1"),
    "touches-paratope": (broken("Toucher", lambda self, net, pres, rng: (
        ac.Selection(alpha_of(net, pres), 0),
        net.paratope.__setitem__((0, 0), 0.5 if net.paratope[0, 0] != 0.5 else 0.25))[0]), "modified the paratope"),
    "crashes": (broken("Crash", lambda self, net, pres, rng: ac.Selection(
        alpha_of(net, pres), 1 // (net.n_antibodies - 1))), "select.* raised ZeroDivisionError"),
    "nan-concentrations": (broken("Nan", lambda self, net, pres, rng: (
        setattr(net, "concentrations", np.full(net.n_antibodies, np.nan)),
        ac.Selection(alpha_of(net, pres), 0))[1]), "not finite"),
    "negative-concentrations": (broken("Negative", lambda self, net, pres, rng: (
        setattr(net, "concentrations", -np.ones(net.n_antibodies)),
        ac.Selection(alpha_of(net, pres), 0))[1]), "negative"),
    "global-random": (broken("Global", lambda self, net, pres, rng: ac.Selection(
        alpha_of(net, pres), int(np.random.randint(net.n_antibodies)))), "deterministic"),
}


class Forgetful(ac.Arbiter):
    """Counts selections across episodes: reset() does not forget."""
    name = "forgetful"
    count = 0

    def choose(self, network, match, rng=None):
        self.count += 1
        return ac.Selection(match.alpha, self.count % network.n_antibodies)


BROKEN_ARBITERS["state-survives-reset"] = (Forgetful, "reset")


@pytest.mark.parametrize("cls,message", BROKEN_ARBITERS.values(), ids=BROKEN_ARBITERS.keys())
def test_check_arbiter_catches(cls, message):
    with pytest.raises(AssertionError, match=message) as info:
        check_arbiter(cls, max_examples=50, settings=NO_SHRINK)
    assert f"arbiter {cls.name!r}" in str(info.value)


def test_check_arbiter_passes_a_good_one_and_a_nameless_one_fails():
    check_arbiter(GoodArbiter, max_examples=20)
    nameless = type("Nameless", (GoodArbiter,), {"name": ""})
    with pytest.raises(AssertionError, match="non-empty string"):
        check_arbiter(nameless)


class CountingSensor(ac.Sensor):
    name = "counter"

    def __init__(self):
        self.n = 0

    def read(self, world):
        self.n += 1
        return self.n


class NoisySensor(ac.Sensor):
    """Noisy the right way: from the generator it is given."""
    name = "noisy"
    requires = (RangeScanner,)

    def reset(self, rng):
        self.rng = rng

    def read(self, world):
        return world.range_scan(np.linspace(-1, 1, 5), 8.0) + self.rng.normal(0, 0.01, 5)


class GlobalNoise(NoisySensor):
    name = "global-noise"

    def read(self, world):
        return world.range_scan(np.linspace(-1, 1, 5), 8.0) + np.random.normal(0, 0.01, 5)


class NoneSensor(ac.Sensor):
    name = "none"

    def read(self, world):
        return None


class Pusher(ac.Sensor):
    name = "pusher"
    requires = (Simulation,)

    def read(self, world):
        world.step(0.1, 0.0)
        return world.odometer


class WantsGps(ac.Sensor):
    name = "gps"
    requires = (RangeScanner, type("Gps", (), {}))

    def read(self, world):
        return 0.0


def test_check_sensor_passes_good_ones():
    check_sensor(NoisySensor, max_examples=15)
    check_sensor(NoisySensor(), FakeWorld(radius=10.0), max_examples=5)


@pytest.mark.parametrize("cls,message", [
    (CountingSensor, "not deterministic"), (GlobalNoise, "not deterministic"), (NoneSensor, "returned None"),
    (Pusher, "moved the world"), (WantsGps, "does not implement Gps")])
def test_check_sensor_catches(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_sensor(cls, max_examples=15, settings=NO_SHRINK)


class Range(ac.Sensor):
    name = "range"
    requires = (RangeScanner,)

    def read(self, world):
        return float(world.range_scan(np.array([0.0]), 8.0)[0])


class Odo(ac.Sensor):
    name = "odo"
    requires = (Odometer,)

    def read(self, world):
        return world.odometer


class Approach(ac.Antibody):
    name = "approach"
    needs = ("range",)

    def command(self, readings):
        return (min(1.0, readings["range"] - 0.5), 0.1)


def antibody(name, command, needs=()):
    return type(name, (ac.Antibody,), {"name": name.lower(), "command": command, "needs": needs})


def test_check_antibody_passes_good_ones():
    check_antibody(Approach, sensors=[Range], max_examples=15)
    check_antibody(Approach, sensors={"range": Range()}, max_examples=5)
    check_antibody(antibody("Fixed", lambda self, r: (0.06, -0.26)), max_examples=5)


@pytest.mark.parametrize("cls,message", [
    (antibody("Nan", lambda self, r: (float("nan"), 0.0)), "non-finite"),
    (antibody("Inf", lambda self, r: (0.0, math.inf)), "non-finite"),
    (antibody("Three", lambda self, r: (0.0, 0.0, 0.0)), r"must return \(v, omega\)"),
    (antibody("Text", lambda self, r: ("fast", 0.0)), "two real numbers"),
    (antibody("Crash", lambda self, r: (1.0 / (r["range"] - r["range"]), 0.0), needs=("range",)),
     "antibody 'crash': command.* raised ZeroDivisionError"),
])
def test_check_antibody_catches(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_antibody(cls, sensors=[Range], max_examples=15, settings=NO_SHRINK)


def test_check_antibody_needs_a_sensor_the_robot_has():
    with pytest.raises(AssertionError, match=r"needs sensors \['range'\]"):
        check_antibody(Approach, sensors=[Odo])


class GoodDetector(ac.AntigenDetector):
    name = "good-detector"
    antigens = ("near", "far", "stalled")
    priorities = (1, 0, 2)
    stall_antigens = frozenset({2})

    def reset(self):
        self.last = None

    def detect(self, readings):
        pres = {0 if readings["range"] < 1.0 else 1}
        if self.last is not None and readings["odo"] == self.last:
            pres.add(2)
        self.last = readings["odo"]
        return ac.Presentation.by_priority(pres, self.priorities)


def detector(name, detect=None, **attrs):
    body = {"name": name.lower(), "antigens": GoodDetector.antigens, "priorities": GoodDetector.priorities,
            "stall_antigens": GoodDetector.stall_antigens, "reset": GoodDetector.reset,
            "detect": detect or GoodDetector.detect, **attrs}
    return type(name, (ac.AntigenDetector,), body)


def test_check_detector_passes_a_good_one():
    check_detector(GoodDetector, sensors=[Range, Odo], max_examples=20)


@pytest.mark.parametrize("cls,message", [
    (detector("Lowest", lambda self, r: ac.Presentation({0, 1}, 1)), "not of the highest priority"),
    (detector("OutOfRange", lambda self, r: ac.Presentation({3}, 3)), "out of range"),
    (detector("Tuple", lambda self, r: ({0}, 0)), "expected a Presentation"),
    (detector("ShortPriorities", priorities=(1, 0)), "one priority per antigen"),
    (detector("FloatPriorities", priorities=(1.0, 0.0, 2.0)), "must be ints"),
    (detector("NoAntigens", antigens=(), priorities=()), "non-empty tuple"),
    (detector("BadStall", stall_antigens=frozenset({5})), "stall_antigens"),
])
def test_check_detector_catches(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_detector(cls, sensors=[Range, Odo], max_examples=20, settings=NO_SHRINK)


class MovedReinforcer(ac.Reinforcer):
    name = "moved"

    def score(self, before, after, presentation, outcome):
        return 0.1 if outcome.distance > 0.01 and not outcome.collided else -0.1


def test_check_reinforcer_passes_good_ones():
    check_reinforcer(MovedReinforcer, sensors=[Range, Odo], max_examples=15)
    check_reinforcer(MovedReinforcer, sensors=[Range, Odo], detector=GoodDetector, max_examples=10)
    check_reinforcer(ScriptedReinforcer(taus=lambda i, p, o: 0.1 * (-1) ** i), sensors=[Odo], max_examples=10)


@pytest.mark.parametrize("score,message", [
    (lambda self, b, a, p, o: float("nan"), "non-finite"),
    (lambda self, b, a, p, o: None, "real number"),
    (lambda self, b, a, p, o: True, "real number"),
    (lambda self, b, a, p, o: 0.1 / o.distance,  # standing still: distance 0
     "reinforcer 'bad': score.* raised ZeroDivisionError"),
])
def test_check_reinforcer_catches(score, message):
    cls = type("Bad", (ac.Reinforcer,), {"name": "bad", "score": score})
    with pytest.raises(AssertionError, match=message):
        check_reinforcer(cls, sensors=[Range, Odo], max_examples=40, settings=NO_SHRINK)


# -- FakeWorld -----------------------------------------------------------------------------------

def test_fake_world_implements_every_protocol():
    w = FakeWorld()
    for proto in (RangeScanner, MarkerCamera, Odometer, Simulation):
        assert isinstance(w, proto)


def test_fake_world_range_scan_is_analytic():
    w = FakeWorld(radius=3.0)
    assert np.allclose(w.range_scan(np.linspace(-np.pi, np.pi, 9), 8.0), 3.0)
    w.set_pose(1.0, 0.0, 0.0)
    got = w.range_scan(np.array([0.0, np.pi, np.pi / 2, -np.pi / 2]), 8.0)
    assert np.allclose(got, [2.0, 4.0, math.sqrt(8.0), math.sqrt(8.0)])
    assert np.allclose(w.range_scan(np.array([np.pi]), 2.5), [2.5])  # clipped at max_range
    w.set_pose(0.0, 0.0, np.pi / 2)
    # a sensor 1 m ahead of the robot (robot frame) sits at world (0, 1): 2 m to the wall ahead
    assert np.allclose(w.range_scan(np.array([0.0]), 8.0, offset=(1.0, 0.0)), [2.0])
    # ... and a sensor 1 m to the robot's left sits at world (-1, 0): 2 m to the wall on its left
    assert np.allclose(w.range_scan(np.array([np.pi / 2]), 8.0, offset=(0.0, 1.0)), [2.0])
    assert w.range_scan(np.zeros((2, 3)), 8.0).shape == (2, 3)


def test_fake_world_markers():
    w = FakeWorld(radius=3.0, markers=(0.0, np.pi / 2), marker_size=0.4)
    seen = w.visible_markers(np.radians(60), 8.0)
    assert [m.marker for m in seen] == [0]
    assert seen[0].bearing == pytest.approx(0.0) and seen[0].distance == pytest.approx(3.0)
    assert seen[0].angular_width == pytest.approx(2 * math.atan(0.2 / 3.0))
    w.set_pose(0.0, 0.0, np.pi / 4)
    both = w.visible_markers(np.radians(100), 8.0)
    assert sorted(m.marker for m in both) == [0, 1]
    assert both[0].bearing == pytest.approx(-np.pi / 4) or both[0].bearing == pytest.approx(np.pi / 4)
    assert w.visible_markers(np.radians(100), 2.0) == []  # out of range
    w.set_pose(0.0, 2.0, 0.0)
    nearest = w.visible_markers(np.radians(359), 8.0)
    assert [m.marker for m in nearest] == [1, 0]  # nearest first


def test_fake_world_steps_collides_and_counts():
    w = FakeWorld(radius=3.0, robot_radius=0.25, dt=0.1, time_limit=1.0)
    assert not w.step(1.0, 0.0)
    assert w.pose[0] == pytest.approx(0.1) and w.odometer == pytest.approx(0.1) and w.time == pytest.approx(0.1)
    w.set_pose(2.7, 0.0, 0.0)
    assert w.step(1.0, 0.0) and w.collided
    assert w.pose[0] == 2.7 and w.odometer == pytest.approx(0.1)
    assert not w.step(0.0, np.pi) and not w.collided
    assert w.pose[2] == pytest.approx(np.pi / 10)
    while not w.done:
        w.step(0.0, 0.0)
    assert w.time == pytest.approx(1.0) and not w.completed
    w.reset()
    assert (w.pose, w.time, w.odometer) == ((0.0, 0.0, 0.0), 0.0, 0.0)
    with pytest.raises(ac.ArbiterInputError, match="pose"):
        w.set_pose(2.9, 0.0, 0.0)
    with pytest.raises(ac.ArbiterInputError, match="step"):
        w.step(float("nan"), 0.0)
    assert w.world_map().walls.shape == (64, 2, 2)


# -- ScriptedReinforcer ----------------------------------------------------------------------------

def test_scripted_reinforcer_from_a_list():
    r = ScriptedReinforcer(taus=[0.1, -0.1, 0.2])
    assert [r.next_tau() for _ in range(5)] == [0.1, -0.1, 0.2, 0.1, -0.1]
    r.reset()
    outcome = ac.IterationOutcome(0, False, 0, 0.0, 0.5)
    assert r.score({}, {}, ac.Presentation({0}, 0), outcome) == 0.1
    once = ScriptedReinforcer(taus=[0.5], cycle=False)
    assert once.next_tau() == 0.5
    with pytest.raises(ac.ArbiterInputError, match="exhausted"):
        once.next_tau()


def test_scripted_reinforcer_from_a_callable():
    seen = []

    def script(i, presentation, outcome):
        seen.append((i, presentation, outcome))
        return -0.1 if presentation is not None and 5 in presentation.presenting else 0.1

    r = ScriptedReinforcer(taus=script)
    pres = ac.Presentation({5, 3}, 5)
    outcome = ac.IterationOutcome(2, True, 0, 0.0, 0.5)
    assert r.score({}, {}, pres, outcome) == -0.1
    assert r.next_tau() == 0.1
    assert seen == [(0, pres, outcome), (1, None, None)]


@pytest.mark.parametrize("taus", [[], [float("nan")], ["x"], 3.0])
def test_scripted_reinforcer_bad_script(taus):
    with pytest.raises(ac.ArbiterInputError, match="^taus"):
        ScriptedReinforcer(taus=taus)


# -- the strategies ---------------------------------------------------------------------------------

@settings(max_examples=50, deadline=None)
@given(networks())
def test_networks_are_valid(net):
    assert 1 <= net.n_antibodies <= 16 and 1 <= net.n_antigens <= 8
    assert net.idiotope.shape == net.paratope.shape and net.concentrations.shape == (net.n_antibodies,)
    assert net.paratope.min() >= 0 and net.paratope.max() <= 1 and net.concentrations.min() >= 0


@settings(max_examples=20, deadline=None)
@given(networks(n=16, l=8))
def test_networks_of_a_given_size(net):
    assert net.paratope.shape == (16, 8)


@settings(max_examples=50, deadline=None)
@given(presentations(8, priorities=(2, 2, 2, 0, 3, 4, 5, 1)))
def test_presentations_with_priorities(pres):
    pri = (2, 2, 2, 0, 3, 4, 5, 1)
    assert pres.presenting and all(0 <= j < 8 for j in pres.presenting)
    assert pri[pres.dominant] == max(pri[j] for j in pres.presenting)


@settings(max_examples=30, deadline=None)
@given(scenarios(n=3, l=2, max_steps=4))
def test_scenarios(scenario):
    net, steps, seed = scenario
    assert net.paratope.shape == (3, 2) and 1 <= len(steps) <= 4 and seed >= 0
    assert all(pres.presenting <= {0, 1} and -1 <= tau <= 1 for pres, tau in steps)


@settings(max_examples=50, deadline=None)
@given(st.data())
def test_poses_fit_the_room(data):
    w = FakeWorld(radius=2.0, robot_radius=0.3)
    x, y, theta = data.draw(poses(w))
    w.set_pose(x, y, theta)
    assert math.hypot(x, y) <= 1.7 + 1e-9


def test_same():
    assert same({"a": np.array([1.0, np.nan])}, {"a": np.array([1.0, np.nan])})
    assert not same({"a": np.array([1.0])}, {"a": np.array([1.0, 2.0])})
    assert same([ac.Presentation({1}, 1)], [ac.Presentation({1}, 1)])
    assert not same((1.0,), [1.0])
    assert same(float("nan"), float("nan")) and not same(1.0, 2.0)
