"""The TurtleBot3 Burger as a second robot: its published numbers, its LDS-01 model (the half
ahead as the Table 1 laser, the rear arc as "blocked behind"), Table 2 scaled to its limits,
conformance, and runs in the maze simulator and in IR-SIM in a world sized for it."""
from __future__ import annotations

import math

import numpy as np
import pytest

import arbiter_core as ac
from arbiter_core.experiments.paratopes import load_builtin_paratope
from arbiter_core.protocols import MarkerSighting
from arbiter_core.testing import FakeWorld, check_detector, check_reinforcer, check_sensor
from arbiter_turtlebot3 import TURTLEBOT3, LdsSensor, Tb3Detector, Tb3Odometry, Tb3Reinforcer
from arbiter_turtlebot3 import spec as tb3

P = load_builtin_paratope("D1")
REG = ac.get_registry()


def test_the_published_numbers():
    assert (tb3.MAX_LINEAR, tb3.MAX_ANGULAR, tb3.RADIUS) == (0.22, 2.84, 0.105)
    lds = LdsSensor()
    assert lds.bearings.shape == (360,) and lds.bearings[0] == 0.0
    assert np.allclose(np.diff(np.degrees(lds.bearings)), 1.0) and lds.bearings[-1] < 2 * math.pi
    assert (lds.range_min, lds.max_range, lds.offset) == (0.12, 3.5, (-0.032, 0.0))
    assert TURTLEBOT3.radius == 0.105 and "sonar" not in " ".join(TURTLEBOT3.sensors)
    assert dict(TURTLEBOT3.optional) == {"tb3-camera": ("door marker seen",)}


class Room(FakeWorld):
    """FakeWorld whose walls are replaced by one range per bearing where given."""

    def __init__(self, near: dict[float, float], **kw):
        super().__init__(**kw)
        self.near = near

    def range_scan(self, bearings, max_range, *, offset=(0.0, 0.0)):
        r = np.full(np.shape(bearings), float(max_range))
        for deg, dist in self.near.items():
            hit = np.abs(((np.degrees(bearings) - deg) + 180) % 360 - 180) < 5.5
            r[hit] = dist
        return r


def readings(world, lds=None):
    lds = lds or LdsSensor(noise_scale=0.0)
    return {"lds-01": lds.read(world), "tb3-odometry": Tb3Odometry().read(world)}


def test_an_object_on_the_right_presents_as_object_right_and_one_behind_as_blocked_behind():
    det = Tb3Detector()
    right = det.detect(readings(Room({-45.0: 0.15})))          # 315 degrees in the scan's own angles
    assert 2 in right.presenting and right.dominant == 2
    assert ac.get_registry().get("detector", "tb3-antigens").antigens[2] == "object right"
    assert 2 in det.detect(readings(Room({315.0: 0.15}))).presenting
    assert 0 in det.detect(readings(Room({40.0: 0.2}))).presenting
    assert 1 in det.detect(readings(Room({0.0: 0.2}))).presenting
    behind = Room({d: 0.1 for d in (90.0, 130.0, 150.0, 170.0, 190.0, 210.0, 230.0, 270.0)})
    det = Tb3Detector()
    first = det.detect(readings(behind))
    assert 1 not in first.presenting                            # nothing ahead: no object in the centre
    stalled = det.detect(readings(behind))                      # did not move: stalled
    scan = readings(behind)["lds-01"]
    assert scan.e_av < 0.147 and {5, 6} <= set(stalled.presenting)
    far = Room({})
    det.reset(), det.detect(readings(far))
    assert 6 not in det.detect(readings(far)).presenting


def test_too_near_reads_as_near_and_no_return_as_the_range():
    scan = LdsSensor(noise_scale=0.0).read(Room({0.0: 0.05}))
    assert scan.z_min == pytest.approx(0.12) and scan.z_max == 3.5
    assert scan.as_array().shape == (360,) and len(scan.ranges) == 181 and len(scan.rear) == 8


@pytest.mark.parametrize("name", TURTLEBOT3.antibodies)
def test_every_command_is_within_the_burgers_limits(name):
    world = FakeWorld(radius=1.5, robot_radius=0.105)
    cam = REG.create("sensor", "tb3-camera")
    antibody = REG.create("antibody", name)
    rng = np.random.default_rng(1)
    for k in range(40):
        world.set_pose(*rng.uniform(-1.0, 1.0, 2) * 0.9, rng.uniform(-math.pi, math.pi))
        r = {**readings(world), "tb3-camera": cam.read(world)}
        antibody.start(r)
        v, omega = antibody.command(r)
        assert abs(v) <= tb3.MAX_LINEAR + 1e-12 and abs(omega) <= tb3.MAX_ANGULAR, (name, v, omega)


def test_table2_is_scaled_to_the_burger():
    fixed = {n: REG.create("antibody", n).nominal_action() for n in TURTLEBOT3.antibodies}
    assert fixed["tb3-fast-centre"] == (0.0, 0.11) and fixed["tb3-wander-max"] == (None, 0.22)
    assert fixed["tb3-slow-left-15"] == pytest.approx((15.0, 0.06 * 0.42))
    assert fixed["tb3-reverse-spin-1"] == pytest.approx((-90.0, -0.15 * 0.42))
    rf, det = Tb3Reinforcer(), Tb3Detector()
    assert rf.forward_distance == pytest.approx(0.75 * 0.11) and rf.object_distance == pytest.approx(0.231)
    assert (det.zav_threshold, det.blocked_distance, det.stall_distance) == pytest.approx((0.189, 0.147, 0.0042))


def test_conformance_without_a_camera_too():
    check_sensor("lds-01", max_examples=10)
    check_detector("tb3-antigens", "turtlebot3", max_examples=10)
    check_reinforcer("tb3-rl", "turtlebot3", max_examples=10)


def test_the_camera_sees_markers_when_the_burger_has_one():
    class Marked(FakeWorld):
        def visible_markers(self, fov, max_range, *, offset=(0.0, 0.0)):
            return [MarkerSighting(0, 0.1, 1.0, 0.2, 0.2)] if fov == pytest.approx(math.radians(62.2)) else []

    view = REG.create("sensor", "tb3-camera").read(Marked())
    assert view.seen and view.blobs[0].bearing == 0.1
    det = Tb3Detector()
    assert 7 in det.detect({**readings(Room({})), "tb3-camera": view}).presenting
    assert 7 not in Tb3Detector().detect(readings(Room({}))).presenting


@pytest.mark.parametrize("world", ["M1-small", "irsim:M1-small"])
def test_it_runs_in_a_world_sized_for_it_on_both_simulators(world):
    if world.startswith("irsim:"):
        pytest.importorskip("irsim")
    a = ac.run_episode(world, "R8", P, 4, robot="turtlebot3", time_limit=30.0)
    b = ac.run_episode(world, "R8", P, 4, robot="turtlebot3", time_limit=30.0)
    assert a.iterations == 60 and [r.chosen for r in a.trace] == [r.chosen for r in b.trace]
    moved = math.dist(a.trace[0].pose[:2], a.trace[-1].pose[:2])
    assert moved > 0.1 and a.collisions < a.iterations


def test_the_example_file_runs_both_stages_reduced(tmp_path):
    """examples/turtlebot3.yaml as shipped, cut to one short run per system and stage."""
    pytest.importorskip("irsim")
    from pathlib import Path

    from arbiter_core.experiments.execution import ExecutorSettings
    from arbiter_core.experiments import RUNS_FILE, load_experiment, read_runs, run_experiment

    example = Path(__file__).resolve().parents[1] / "examples" / "turtlebot3.yaml"
    exp = load_experiment(example, overrides=["time_limit=5", "stages.0.runs={D1: 1}", "stages.1.runs={D2: 1}",
                                              "report.trajectories=0", "report.plots=false"])
    assert exp.robot == "turtlebot3"
    run_experiment(exp, tmp_path / "out", executor=ExecutorSettings(workers=1), progress=False, log=lambda s: None)
    recs = read_runs(tmp_path / "out" / RUNS_FILE)
    assert sorted((r["stage"], r["system"]) for r in recs) == [("irsim", "I_D"), ("irsim", "R8"),
                                                              ("maze", "I_D"), ("maze", "R8")]
    assert all(r["iterations"] == 10 and r["world"] in ("M1-small", "irsim:M1-small") for r in recs)
