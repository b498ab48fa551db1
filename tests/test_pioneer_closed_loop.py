"""Closed-loop episodes of the pioneer3dx robot, and the loop's errors on bad input.

The one-door world (``tests/fixtures/worlds/one_door.yaml``) needs the maze
simulator's YAML loader; those tests skip while it is not registered.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import arbiter_core as ac
from arbiter_core import ArbiterInputError, RobotSpec, UnknownComponentError, get_registry, hookimpl
from arbiter_core.episode import run_episode
from arbiter_core.testing import FakeWorld

FIXTURES = Path(__file__).parent / "fixtures" / "worlds"
ONE_DOOR = FIXTURES / "one_door.yaml"
P = np.random.default_rng(7).uniform(0.5, 0.75, (16, 8))


def fake(**kw):
    kw.setdefault("radius", 4.0)
    kw.setdefault("time_limit", 60.0)
    return FakeWorld(**kw)


# -- the loop with the analytic FakeWorld (always available) -------------------------------

def test_idiotypic_drives_the_pioneer_in_a_round_room():
    res = run_episode(fake(), "idiotypic", P, 3, robot="pioneer3dx")
    assert res.iterations == 120 and res.T == pytest.approx(60.0)
    assert len(res.trace) == 120
    assert sum(res.antibody_usage) == 120
    assert res.final_paratope.shape == (16, 8)
    taus = {round(r.tau, 6) for r in res.trace}
    assert taus <= {0.1, -0.1, -0.2}
    # the robot moves: it is not stalled most of the time
    assert res.stall_iterations < res.iterations / 2


def test_fake_world_episodes_are_deterministic_by_seed():
    a = run_episode(fake(), "idiotypic", P, 11, robot="pioneer3dx")
    b = run_episode(fake(), "idiotypic", P, 11, robot="pioneer3dx")
    c = run_episode(fake(), "idiotypic", P, 12, robot="pioneer3dx")
    assert [(r.chosen, r.tau, r.pose) for r in a.trace] == [(r.chosen, r.tau, r.pose) for r in b.trace]
    assert np.array_equal(a.final_paratope, b.final_paratope)
    assert [r.pose for r in a.trace] != [r.pose for r in c.trace]     # sensor noise differs


def test_reusing_queries_while_still_changes_nothing():
    off = {n: {"reuse_when_still": False} for n in ("laser", "sonar", "camera")}
    for world in (fake(time_limit=30.0), str(ONE_DOOR)):
        a = run_episode(world, "idiotypic", P, 4, robot="pioneer3dx", time_limit=30.0)
        if not isinstance(world, str):
            world.reset()
        b = run_episode(world, "idiotypic", P, 4, robot="pioneer3dx", time_limit=30.0, components=off)
        assert [(r.pose, r.chosen, r.tau) for r in a.trace] == [(r.pose, r.chosen, r.tau) for r in b.trace]


def test_component_parameters_reach_the_components():
    # a laser without noise and an RL scheme that never rewards: every tau is a failure
    res = run_episode(fake(time_limit=10.0), "idiotypic", P, 0, robot="pioneer3dx",
                      components={"laser": {"noise": 0.0}, "pioneer-rl": {"success": -0.1}})
    assert all(r.tau < 0 for r in res.trace)


# -- bad input --------------------------------------------------------------------------

def test_bad_paratope_shape_and_values():
    with pytest.raises(ArbiterInputError, match="paratope.*16 x 8"):
        run_episode(fake(), "idiotypic", np.full((16, 7), 0.5), 0, robot="pioneer3dx")
    with pytest.raises(ArbiterInputError, match="paratope.*<= 1"):
        run_episode(fake(), "idiotypic", np.full((16, 8), 1.5), 0, robot="pioneer3dx")
    with pytest.raises(ArbiterInputError, match="paratope.*>= 0"):
        run_episode(fake(), "idiotypic", np.full((16, 8), -0.1), 0, robot="pioneer3dx")


def test_unknown_world_arbiter_robot_and_component():
    with pytest.raises(ArbiterInputError, match="world"):
        run_episode("no-such-world", "idiotypic", P, 0, robot="pioneer3dx")
    with pytest.raises(UnknownComponentError, match="arbiter"):
        run_episode(fake(), "no-such-arbiter", P, 0, robot="pioneer3dx")
    with pytest.raises(UnknownComponentError, match="robot"):
        run_episode(fake(), "idiotypic", P, 0, robot="pioneer9")
    with pytest.raises(ArbiterInputError, match="components.*lazer"):
        run_episode(fake(), "idiotypic", P, 0, components={"lazer": {"noise": 0}}, robot="pioneer3dx")
    with pytest.raises(ArbiterInputError, match="laser.*unknown parameter 'nosie'"):
        run_episode(fake(), "idiotypic", P, 0, components={"laser": {"nosie": 0}}, robot="pioneer3dx")


class _BadRobots:
    @staticmethod
    @hookimpl
    def arbiter_register(register):
        from arbiter_pioneer import PIONEER3DX
        register.add_robot(RobotSpec("bad-antibody", PIONEER3DX.sensors, PIONEER3DX.detector,
                                     PIONEER3DX.antibodies[:-1] + ("reverse-3",), PIONEER3DX.reinforcer))
        register.add_robot(RobotSpec("bad-sensor", PIONEER3DX.sensors + ("radar",), PIONEER3DX.detector,
                                     PIONEER3DX.antibodies, PIONEER3DX.reinforcer))


def _registry():
    import arbiter_idiotypic.plugin
    import arbiter_pioneer.plugin
    return ac.registry_from_plugins([arbiter_pioneer.plugin, arbiter_idiotypic.plugin, _BadRobots])


def test_unknown_antibody_and_sensor_names():
    reg = _registry()
    with pytest.raises(UnknownComponentError, match="antibody 'reverse-3'.*did you mean"):
        run_episode(fake(), "idiotypic", P, 0, robot="bad-antibody", registry=reg)
    with pytest.raises(UnknownComponentError, match="sensor 'radar'"):
        run_episode(fake(), "idiotypic", P, 0, robot="bad-sensor", registry=reg)


@pytest.mark.parametrize("delta", [0, -0.5, float("nan"), "half"])
def test_bad_delta(delta):
    with pytest.raises(ArbiterInputError, match="delta"):
        run_episode(fake(), "idiotypic", P, 0, delta=delta, robot="pioneer3dx")


def test_delta_must_be_a_multiple_of_dt():
    with pytest.raises(ArbiterInputError, match="delta.*multiple.*dt=0.1"):
        run_episode(fake(), "idiotypic", P, 0, delta=0.25, robot="pioneer3dx")
    with pytest.raises(ArbiterInputError, match="delta"):
        run_episode(fake(), "idiotypic", P, 0, delta=0.05, robot="pioneer3dx")
    res = run_episode(fake(time_limit=3.0), "idiotypic", P, 0, delta=0.3, robot="pioneer3dx")
    assert res.iterations == 10


@pytest.mark.parametrize("dt", [0.0, -0.1])
def test_bad_dt(dt):
    with pytest.raises(ArbiterInputError, match="dt"):
        run_episode(fake(dt=dt), "idiotypic", P, 0, robot="pioneer3dx")


# -- the maze simulator ------------------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_one_door_world_completes_for_idiotypic(seed):
    res = run_episode(ONE_DOOR, "idiotypic", P, seed, robot="pioneer3dx", time_limit=300.0)
    assert res.completed, f"seed {seed}: not through the door in {res.T:.0f} s ({res.doors_crossed} doors)"
    assert res.doors_crossed == 1
    assert res.T < 300.0


def test_one_door_world_is_deterministic_by_seed():
    a = run_episode(ONE_DOOR, "idiotypic", P, 5, robot="pioneer3dx", time_limit=120.0)
    b = run_episode(ONE_DOOR, "idiotypic", P, 5, robot="pioneer3dx", time_limit=120.0)
    assert a.T == b.T and a.stalls == b.stalls
    assert [(r.pose, r.chosen, r.tau) for r in a.trace] == [(r.pose, r.chosen, r.tau) for r in b.trace]
    assert np.array_equal(a.final_paratope, b.final_paratope)


def test_rear_sonars_see_a_wall_behind_and_not_one_in_front(tmp_path):
    """The rear sonars read the west wall when it is behind the robot, and read exactly the
    same as in a world without that wall when the robot faces it (the laser sees it then)."""
    import yaml
    from arbiter_pioneer.laser import LaserSensor
    from arbiter_pioneer.sonar import SonarSensor
    data = yaml.safe_load(ONE_DOOR.read_text())
    assert data["walls"][0][1:3] == [[0, 4], [0, 0]]                  # the west wall of room A
    data["walls"][0:1] = [data["walls"][0][:2], data["walls"][0][2:]]   # ... cut out
    no_west = tmp_path / "no_west.yaml"
    no_west.write_text(yaml.safe_dump(data))
    reg = get_registry()
    sims = [reg.open_world(str(f), robot_radius=0.25) for f in (ONE_DOOR, no_west)]
    sonar, laser = SonarSensor(lazy=False), LaserSensor(noise=0.0)
    for sim in sims:
        sim.reset(seed=0)
    # at the start the robot faces east, the west wall 0.4 m behind its centre
    with_wall, without = (sonar.read(sim) for sim in sims)
    assert with_wall.ranges[3:5].max() < 0.3                  # the transducers at +-170 degrees
    assert with_wall.e_av < without.e_av - 1.0
    assert without.ranges[2:6].min() > 3.0                     # nothing behind but the open west
    assert laser.read(sims[0]).ranges[90] > 3.0                # open floor ahead
    # turned round on the spot the wall is 0.4 m in front: the laser sees it, the sonars do not
    for sim in sims:
        sim.set_pose(0.4, 1.0, math.pi)
    assert laser.read(sims[0]).ranges[90] == pytest.approx(0.4 - 0.15)    # from the laser at the front
    assert laser.read(sims[1]).ranges[90] == 8.0
    # (the two side transducers at +-90 degrees have cones reaching 15 degrees forward, so one
    # grazes the wall 2 m along it; the six rear-facing ones are blind to it)
    assert np.array_equal(sonar.read(sims[0]).ranges[1:7], sonar.read(sims[1]).ranges[1:7])
    assert sonar.read(sims[0]).e_av > 1.0
