"""The minimal world and the extra protocols: a world serves what it can, a robot whose
sensors it cannot serve is refused in one line before the run, and a robot may run without
the sensors it lists as optional (whose antigens then never present)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import arbiter_core as ac
from arbiter_core import hookimpl
from arbiter_core.experiments.paratopes import load_builtin_paratope
from arbiter_core.protocols import MarkerCamera, RangeScanner, Simulation, SonarRays, offered, unserved
from arbiter_core.testing import FakeWorld

P = load_builtin_paratope("D1")


class LaserOnly:
    """A FakeWorld that serves range scans from one point and nothing else a sensor asks for."""

    name = "laser-only"

    def __init__(self, **kw):
        self._w = FakeWorld(**kw)
        self.dt, self.time_limit = self._w.dt, self._w.time_limit

    time = property(lambda s: s._w.time)
    pose = property(lambda s: s._w.pose)
    odometer = property(lambda s: s._w.odometer)
    collided = property(lambda s: s._w.collided)
    doors_crossed = property(lambda s: s._w.doors_crossed)
    n_doors = property(lambda s: s._w.n_doors)
    completed = property(lambda s: s._w.completed)
    done = property(lambda s: s._w.time >= s.time_limit - 1e-9)

    def reset(self, seed=None):
        self._w.reset(seed)

    def step(self, v, omega):
        return self._w.step(v, omega)

    def world_map(self):
        return self._w.world_map()

    def range_scan(self, bearings, max_range, *, offset=(0.0, 0.0)):
        return self._w.range_scan(bearings, max_range, offset=offset)


def test_the_simulation_is_the_minimal_world_and_sensing_is_extra():
    world = LaserOnly()
    assert isinstance(world, Simulation) and isinstance(world, RangeScanner)
    assert not isinstance(world, SonarRays) and not isinstance(world, MarkerCamera)
    assert [p.__name__ for p in offered(world)] == ["RangeScanner", "Odometer", "CollisionSensor"]
    assert all(isinstance(FakeWorld(), p) for p in (Simulation, RangeScanner, SonarRays, MarkerCamera))


class Watch:
    def __init__(self):
        self.started = 0

    @hookimpl
    def arbiter_episode_start(self, episode):
        self.started += 1


def test_a_robot_the_world_cannot_serve_is_refused_in_one_line_before_the_run():
    watch = Watch()
    reg = ac.registry_from_plugins([watch], entry_points=True)
    with pytest.raises(ac.ArbiterInputError) as err:
        ac.run_episode(LaserOnly(), "R8", P, 0, robot="pioneer3dx", registry=reg)
    msg = str(err.value)
    assert "\n" not in msg and watch.started == 0
    assert msg.startswith("world 'laser-only' cannot serve robot 'pioneer3dx': ")
    assert "sensor 'sonar' needs SonarRays" in msg and "sensor 'camera' needs MarkerCamera" in msg
    assert "the world offers RangeScanner, Odometer, CollisionSensor" in msg
    assert "it can run without: sonar, camera" in msg and "sensor 'laser'" not in msg
    assert unserved(LaserOnly(), {"laser": reg.create("sensor", "laser")}) == []


def test_without_its_optional_sensors_the_robot_runs_and_their_antigens_never_present():
    res = ac.run_episode(LaserOnly(time_limit=40.0), "R8", P, 3, robot="pioneer3dx", absent=("sonar", "camera"))
    assert res.iterations == 80
    shown = {j for r in res.trace for j in r.presenting}
    assert not shown & {6, 7}
    assert res.stall_iterations == sum(5 in r.presenting for r in res.trace)
    tb3 = ac.run_episode(LaserOnly(time_limit=20.0, robot_radius=0.105), "idiotypic", P, 3, robot="turtlebot3",
                         absent=["tb3-camera"])
    assert tb3.iterations == 40 and not {j for r in tb3.trace for j in r.presenting} & {7}


@pytest.mark.parametrize("absent, words", [
    (("laser",), "robot 'pioneer3dx' cannot run without sensor 'laser' (the sensors it can run without: sonar, camera)"),
    (("lazer",), "cannot run without sensor 'lazer'"),
])
def test_only_optional_sensors_may_be_absent(absent, words):
    with pytest.raises(ac.ArbiterInputError, match=words.replace("(", r"\(").replace(")", r"\)")):
        ac.run_episode(FakeWorld(time_limit=1.0), "R8", P, 0, robot="pioneer3dx", absent=absent)


def test_a_sensor_with_a_new_query_is_served_by_the_worlds_that_implement_it():
    """The documented recipe (docs/plugins.md): a protocol, a sensor that requires it, the
    worlds that implement it; nothing else changes."""
    from typing import Protocol, runtime_checkable

    @runtime_checkable
    class Thermometer(Protocol):
        def temperature(self) -> float: ...

    class Warm(FakeWorld):
        def temperature(self):
            return 21.5 + math.hypot(*self.pose[:2])

    class Thermo(ac.Sensor):
        name = "thermo"
        requires = (Thermometer,)

        def read(self, world):
            return world.temperature()

    assert unserved(FakeWorld(), {"thermo": Thermo()}) == [("thermo", Thermometer)]
    assert unserved(Warm(), {"thermo": Thermo()}) == []
    assert Thermo().read(Warm()) == pytest.approx(21.5)
    assert np.isfinite(Thermo().read(Warm(start=(0.5, 0.0, 0.0))))


def test_validate_refuses_a_world_that_cannot_serve_the_robot_at_the_stage(tmp_path):
    import types

    from arbiter_core.experiments import ConfigError, parse_experiment
    plugin = types.ModuleType("laser_only_world")
    plugin.arbiter_register = hookimpl(lambda register: register.add_world(
        "laser-only", lambda robot_radius=0.25, time_limit=60.0: LaserOnly(robot_radius=robot_radius,
                                                                           time_limit=time_limit)))
    reg = ac.registry_from_plugins([plugin], entry_points=True)
    text = ("robot: pioneer3dx\nsystems: {A: R8}\n"
            "stages: [{name: s, world: laser-only, systems: [A], runs: {D1: 1}}]\n")
    with pytest.raises(ConfigError, match=r"stages\[0\]\.world: world 'laser-only' cannot serve robot 'pioneer3dx'"):
        parse_experiment(text, filename="x.yaml", registry=reg)
    ok = text.replace("pioneer3dx", "pioneer3dx").replace("world: laser-only", "world: M1")
    assert parse_experiment(ok, filename="x.yaml", registry=reg).robot == "pioneer3dx"
