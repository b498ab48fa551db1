"""The fused path (one compiled loop per episode) against the plugin path it must equal: whole
episodes field by field, the fallback for anything not built in, and the path switch."""
from __future__ import annotations

import math

import numpy as np
import pytest

import arbiter_core as ac
from arbiter_core import fused, kernels
from arbiter_core.episode import Episode
from arbiter_core.experiments import load_builtin_paratope

pytestmark = pytest.mark.skipif(not kernels.numba_present(), reason="numba is not installed: no fused path")

P1, P2 = load_builtin_paratope("D1"), load_builtin_paratope("D2")
RESULT_FIELDS = ("T", "stalls", "completed", "iterations", "mu_count", "stall_iterations", "stall_differences",
                 "collisions", "doors_crossed", "antibody_usage", "arbiter_statistics", "final_pose",
                 "final_doors_closed")


def episode(path: str, world: str, arbiter, paratope, seed: int, robot: str = "pioneer3dx", **options):
    """One episode on ``path`` ("fused", "plugin" or "numpy"), run to its end."""
    with kernels.running("numpy" if path == "numpy" else "numba", fused=path == "fused"):
        ep = Episode(world, arbiter, paratope, seed, robot=robot, **options)
        took_fused = fused.parts(ep) is not None
        return ep.run(), took_fused


def assert_same(a, b):
    for name in RESULT_FIELDS:
        assert getattr(a, name) == getattr(b, name), name
    assert np.array_equal(a.final_paratope, b.final_paratope)
    assert len(a.trace) == len(b.trace)
    for x, y in zip(a.trace, b.trace):
        assert x == y, (x, y)


CASES = [
    ("M1", "idiotypic", {}, P1, {}),
    ("M2", "idiotypic", {"stimulation": "paratope"}, P1, {}),      # Eq. 8 read with P itself
    ("M1", "R8", {}, P2, {}),
    ("M1", "R2", {}, P1, {}),
    ("M1", "R6", {}, P2, {}),
    ("M1", "R1", {}, P1, {}),
    ("M2", "rl-only", {}, P1, {}),
    ("M1", "table", {"policy": {0: 6, 1: 0, 2: 7, 3: 11, 4: 12, 5: [14, 15], 6: 3, 7: 13}}, P1, {}),
    ("M2", "idiotypic", {"b": 40.0, "k1": 0.6, "step": 0.5, "total": 1.0}, P2,
     {"components": {"pioneer-rl": {"object_rule": "cleared", "stall_rule": "moved_clear",
                                     "marker_rule": "marker_approach", "rules": {"open": "distance_zav"}},
                     "laser": {"noise": 0.02, "noise_on_max": True}, "pioneer-antigens": {"first_iteration_stalled": True}},
      "world_options": {"actuation_noise": 0.05}}),
    ("M1", "R9", {}, P2, {"components": {"laser": {"noise": 0.0}, "camera": {"fov": 90.0},
                                         "wander-max": {"gain": 3.0}, "fast-centre": {"linear": 0.7},
                                         "pioneer-rl": {"object_rule": "grew_by_margin", "collision_fails": False}}}),
    # The TurtleBot3 Burger: the LDS-01's noise is on by default; its camera is optional.
    ("M1", "idiotypic", {}, P1, {"robot": "turtlebot3"}),
    ("M2", "idiotypic", {"b": 40.0}, P2, {"robot": "turtlebot3", "absent": ("tb3-camera",),
                                          "world_options": {"actuation_noise": 0.05}}),
    ("M1", "R8", {}, P2, {"robot": "turtlebot3", "absent": ("tb3-camera",)}),
    ("M2", "R3", {}, P1, {"robot": "turtlebot3", "components": {
        "lds-01": {"noise_scale": 0.0}, "tb3-camera": {"fov": 90.0}, "tb3-wander-max": {"gain": 3.0},
        "tb3-rl": {"object_rule": "cleared", "stall_rule": "moved_clear", "marker_rule": "marker_approach"},
        "tb3-antigens": {"first_iteration_stalled": True}}}),
    ("M1", "table", {"policy": {0: 6, 1: 0, 2: 7, 3: 11, 4: 12, 5: [14, 15], 6: 3, 7: 13}}, P1,
     {"robot": "turtlebot3", "components": {"lds-01": {"noise_scale": 2.0}, "tb3-antigens": {"sonar": None}}}),
]


@pytest.mark.parametrize("world, arbiter, params, paratope, options", CASES)
def test_a_fused_episode_is_the_plugin_episode(world, arbiter, params, paratope, options):
    """Every result field, the final paratope and every trace record, to the bit."""
    kw = dict(arbiter_params=params, time_limit=300.0, **options)
    plugin, _ = episode("plugin", world, arbiter, paratope, 11, **kw)
    fast, took = episode("fused", world, arbiter, paratope, 11, **kw)
    assert took
    assert_same(plugin, fast)


def test_the_numpy_oracle_episode_is_the_fused_episode():
    kw = dict(time_limit=120.0)
    slow, took = episode("numpy", "M1", "R7", P1, 5, **kw)
    fast, _ = episode("fused", "M1", "R7", P1, 5, **kw)
    assert not took
    assert_same(slow, fast)


def test_an_episode_started_on_the_plugin_path_finishes_fused_the_same():
    with kernels.running("numba", fused=True):
        a = Episode("M1", "idiotypic", P1, 3, time_limit=200.0, robot="pioneer3dx")
        for _ in range(37):
            a.step()
        a = a.run()
    plugin, _ = episode("plugin", "M1", "idiotypic", P1, 3, time_limit=200.0)
    assert_same(plugin, a)


class Mine(ac.Arbiter):
    """A third-party arbiter: always antibody 3."""

    name = "mine"

    def choose(self, network, match, rng=None):
        return ac.Selection(match.alpha, 3)


def test_anything_not_built_in_stays_on_the_plugin_path():
    from arbiter_probabilistic.arbiter import ProbabilisticArbiter
    from arbiter_pioneer.laser import LaserSensor

    class Noisier(LaserSensor):
        name = "laser"

    class Subclassed(ProbabilisticArbiter):
        name = "subclassed"

    with kernels.running("numba", fused=True):
        for arbiter in (Mine(), Subclassed()):
            assert fused.parts(Episode("M1", arbiter, P1, 1, time_limit=5.0, robot="pioneer3dx")) is None
        ep = Episode("M1", "idiotypic", P1, 1, time_limit=5.0, robot="pioneer3dx")
        assert fused.parts(ep) is not None
        ep.sensors["laser"] = Noisier()
        assert fused.parts(ep) is None
        from arbiter_core.testing import FakeWorld
        world = FakeWorld()
        assert fused.parts(Episode(world, "idiotypic", P1, 1, time_limit=5.0, robot="pioneer3dx")) is None
        ep = Episode("M1", "idiotypic", P1, 1, time_limit=5.0, robot="pioneer3dx")
        ep.arbiter.reading = "new option"            # an option the compiled step does not know
        assert fused.parts(ep) is None


@pytest.mark.parametrize("robot, absent, components", [
    ("turtlebot3", (), {"tb3-camera": {"round_pixels": True}}), ("pioneer3dx", ("camera",), {}),
    ("pioneer3dx", ("sonar",), {})])
def test_an_option_a_part_does_not_know_or_a_sensor_absent_runs_as_on_the_plugin_path(robot, absent, components):
    """An option the robot's part does not reproduce (the TurtleBot3's camera rounding its
    pixels), or the Pioneer run without one of its optional sensors, keeps the plugin path:
    the same episode with the fused path on and off."""
    kw = dict(robot=robot, absent=absent, components=components, time_limit=120.0)
    with kernels.running("numba", fused=True):
        ep = Episode("M1", "idiotypic", P1, 6, **kw)
        assert fused.parts(ep) is None
        res = ep.run()
    with kernels.running("numba", fused=False):
        ref = Episode("M1", "idiotypic", P1, 6, **kw).run()
    assert_same(ref, res)


def test_a_third_party_arbiter_runs_as_before():
    with kernels.running("numba", fused=True):
        res = Episode("M1", Mine(), P1, 2, time_limit=30.0, robot="pioneer3dx").run()
    with kernels.running("numba", fused=False):
        ref = Episode("M1", Mine(), P1, 2, time_limit=30.0, robot="pioneer3dx").run()
    assert_same(ref, res)
    assert res.antibody_usage[3] == res.iterations


def test_an_observer_of_every_iteration_keeps_the_plugin_path():
    reg = ac.get_registry()
    with kernels.running("numba", fused=True):
        ep = Episode("M1", "idiotypic", P1, 1, time_limit=5.0, registry=reg, robot="pioneer3dx")
        ep._observe = True
        assert ep.observed and fused.parts(ep) is None


def test_an_overflowing_network_is_the_same_error_on_both_paths():
    for path in ("plugin", "fused"):
        with kernels.running("numba", fused=path == "fused"):
            ep = Episode("M1", "idiotypic", P1, 1, time_limit=60.0, robot="pioneer3dx")
            ep.network.concentrations[2] = np.inf
            with pytest.raises(ac.ArbiterInputError, match="concentrations became NaN or inf"):
                ep.run()


def test_the_fused_switch_is_read_from_the_environment(monkeypatch):
    monkeypatch.setenv("ARBITER_FUSED", "maybe")
    with pytest.raises(ac.ArbiterInputError, match="ARBITER_FUSED: expected 0 or 1, got 'maybe'"):
        kernels.fused_requested()
    monkeypatch.setenv("ARBITER_FUSED", "0")
    assert kernels.fused_requested() is False
    monkeypatch.delenv("ARBITER_FUSED")
    assert kernels.fused_requested() is True


@pytest.mark.parametrize("robot, threshold, shift", [
    ("pioneer3dx", "object distance", 0.05), ("pioneer3dx", "Z_av threshold", 0.05),
    ("pioneer3dx", "stall distance", 0.02), ("pioneer3dx", "blocked distance", 0.3),
    ("pioneer3dx", "open space's forward distance", -0.3), ("pioneer3dx", "k1", 0.05),
    ("turtlebot3", "object distance", 0.02), ("turtlebot3", "blocked distance", 3.0),
])
def test_the_comparison_fails_when_a_single_threshold_differs(robot, threshold, shift):
    """A fused part with one threshold moved gives another episode: the test above would catch
    a part that differs from its component by one threshold."""
    from arbiter_core.robotkit import fused_sensing as L
    with kernels.running("numba", fused=True):
        ep = Episode("M1", "idiotypic", P1, 4, time_limit=600.0, robot=robot)
        parts = fused.parts(ep)
        R, A = parts[1].state, parts[2].state
        if threshold == "k1":
            A[0][1] += shift
        elif threshold == "open space's forward distance":
            fused.fview(R, L.RULE_OPTS, 40).reshape(8, 5)[3, 3] += shift
        else:
            R[0][{"object distance": L.OBJECT_D, "Z_av threshold": L.ZAV_T, "stall distance": L.STALL_D,
                  "blocked distance": L.BLOCKED_D}[threshold]] += shift
        ep._absorb(fused.run(ep, parts))
        while not ep.sim.done:
            ep.step()
        moved = ep.result()
    plugin, _ = episode("plugin", "M1", "idiotypic", P1, 4, robot=robot, time_limit=600.0)
    assert moved.trace != plugin.trace


def test_the_fused_loop_keeps_the_time_and_door_bookkeeping():
    res, took = episode("fused", "M1", "idiotypic", P1, 9, time_limit=1500.0)
    assert took and res.iterations == len(res.trace)
    times = [r.time for r in res.trace]
    assert times == sorted(times) and all(math.isclose(b - a, 0.5) for a, b in zip(times, times[1:]))
    closed = [sum(r.doors_closed) for r in res.trace]
    assert closed == sorted(closed) and (res.completed or res.T == 1500.0)
