"""The maze simulation: kinematics, stalls, doors, the camera, determinism, protocols."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arbiter_core import ArbiterInputError, get_registry
from arbiter_core.protocols import (CollisionSensor, MarkerCamera, Odometer, RangeScanner, Simulation,
                                    WorldMap)
from arbiter_maze import M1, MazeSim, world_from_dict

LASER = np.linspace(-math.pi / 2, math.pi / 2, 181)

# Two rooms, 4 m x 4 m each, side by side; a 1.4 m door at x = 4, y in [1.3, 2.7]; a
# 1.2 m door at x = 8 (the east wall), leading outside into a strip 2 m wide.
TWO_ROOMS = {
    "name": "two-rooms",
    "start": [1.0, 2.0, 0],
    "walls": [[[0, 0], [10, 0], [10, 4], [0, 4], [0, 0]],
              [[4, 0], [4, 1.3]], [[4, 2.7], [4, 4]],
              [[8, 0], [8, 1.4]], [[8, 2.6], [8, 4]]],
    "obstacles": [{"center": [6.0, 2.8], "size": [0.4, 0.4]}],
    "doors": [{"line": [[4, 1.3], [4, 2.7]], "marker": {"size": 0.5}},
              {"line": [[8, 1.4], [8, 2.6]], "marker": {"size": 0.5, "height": 0.3}}],
}


def make(**kw) -> MazeSim:
    return MazeSim(world_from_dict(TWO_ROOMS, source="two_rooms.yaml"), **kw)


def drive(sim: MazeSim, v: float, w: float, steps: int) -> int:
    hits = 0
    for _ in range(steps):
        if sim.done:
            break
        hits += sim.step(v, w)
    return hits


def test_implements_the_core_protocols():
    sim = make()
    for proto in (Simulation, RangeScanner, MarkerCamera, Odometer, CollisionSensor):
        assert isinstance(sim, proto)
    assert isinstance(sim.world_map(), WorldMap)
    assert sim.dt == 0.1 and sim.time_limit == 1500.0 and sim.n_doors == 2


def test_straight_line_and_arc_kinematics():
    sim = make()
    assert not drive(sim, 0.5, 0.0, 10)                      # 1 s at 0.5 m/s
    x, y, th = sim.pose
    assert (x, y, th) == pytest.approx((1.5, 2.0, 0.0), abs=1e-12)
    assert sim.odometer == pytest.approx(0.5, abs=1e-12)
    assert sim.time == pytest.approx(1.0, abs=1e-12)
    sim.reset()
    drive(sim, 0.2, math.pi / 2, 10)                          # a quarter circle of radius 0.4/pi
    rad = 0.2 / (math.pi / 2)
    assert sim.pose == pytest.approx((1.0 + rad, 2.0 + rad, math.pi / 2), abs=1e-12)
    assert sim.odometer == pytest.approx(0.2, abs=1e-12)
    sim.reset()
    drive(sim, 0.0, 1.0, 10)                                   # turning on the spot
    assert sim.pose == pytest.approx((1.0, 2.0, 1.0), abs=1e-12) and sim.odometer == 0.0


def test_a_move_into_a_wall_does_not_happen():
    sim = make()
    sim.set_pose(0.3, 2.0, math.pi)                            # facing the west wall, 0.05 m gap
    before = sim.pose
    assert sim.step(1.0, 0.3) is True                          # 0.1 m would overlap
    assert sim.collided and sim.pose == before and sim.odometer == 0.0
    assert sim.time == pytest.approx(0.1)                      # time still passes
    assert sim.step(0.0, 0.5) is False                         # turning on the spot is free
    assert sim.step(-0.5, 0.0) is False and not sim.collided   # backing away is free
    # a move ending exactly in contact is allowed; only overlap is refused
    sim.set_pose(0.375, 2.0, math.pi)
    assert sim.step(2.0, 0.0) is True
    assert sim.step(1.25, 0.0) is False and sim.pose[0] == 0.25


def test_a_ray_along_a_wall_sees_its_end():
    sim = make()
    sim.set_pose(4.0, 2.0, math.pi / 2)                        # in the doorway, on the wall's line
    assert sim.range_scan(LASER, 8.0)[90] == pytest.approx(0.7, abs=1e-9)   # the jamb end (4, 2.7)
    assert sim.range_scan(np.array([math.pi]), 8.0)[0] == pytest.approx(0.7, abs=1e-9)


def test_fast_moves_cannot_tunnel_through_a_wall():
    sim = make()
    sim.set_pose(3.6, 0.6, 0.0)                                # west of the wall x = 4, y < 1.3
    assert sim.step(20.0, 0.0) is True                         # 2 m in one step would cross it
    assert sim.pose[:2] == (3.6, 0.6)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.floats(-2.0, 2.0), st.floats(-3.0, 3.0)), min_size=1, max_size=60),
       st.integers(0, 2**31))
def test_the_robot_never_ends_a_step_overlapping_geometry(commands, seed):
    sim = make(actuation_noise=0.2)
    sim.reset(seed=seed)
    world = sim.world
    for v, w in commands:
        for _ in range(5):
            if sim.done:
                return
            sim.step(v, w)
            x, y, _ = sim.pose
            assert world.blocked_by(x, y, sim.robot_radius - 1e-9) is None
            for door, shut in zip(world.doors, sim.doors_closed):
                if shut:
                    (ax, ay), (bx, by) = door.line
                    t = np.clip(((x - ax) * (bx - ax) + (y - ay) * (by - ay)) / door.width ** 2, 0, 1)
                    assert math.hypot(x - ax - t * (bx - ax), y - ay - t * (by - ay)) >= sim.robot_radius - 1e-9


def _through_first_door(sim: MazeSim) -> None:
    sim.set_pose(3.0, 2.0, 0.0)
    steps = 0
    while sim.doors_crossed == 0:
        assert sim.step(0.5, 0.0) is False
        steps += 1
        assert steps < 40


def test_a_crossed_door_closes_and_then_blocks_scans_and_motion():
    sim = make()
    sim.set_pose(3.0, 2.0, 0.0)
    through = sim.range_scan(np.array([math.pi]), 8.0)[0]
    assert through == pytest.approx(3.0, abs=1e-9)                # west wall, 3 m behind
    assert sim.range_scan(np.array([0.0]), 8.0)[0] == pytest.approx(7.0, abs=1e-9)  # through both doorways
    _through_first_door(sim)
    x = sim.pose[0]
    assert sim.doors_closed == (True, False) and not sim.completed
    assert 4.25 - 1e-9 <= x < 4.30 + 1e-9                      # closed as soon as the disc cleared the line
    # the doorway now reads as a wall behind the robot
    assert sim.range_scan(np.array([math.pi]), 8.0)[0] == pytest.approx(x - 4.0, abs=1e-9)
    assert through > x - 4.0
    # and blocks motion back
    sim.set_pose(4.3, 2.0, math.pi)
    assert sim.step(1.0, 0.0) is True
    # its marker is no longer reported, the next door's is
    sim.set_pose(4.5, 2.0, 0.0)
    seen = sim.visible_markers(math.radians(60), 8.0)
    assert [m.marker for m in seen] == [1]


def test_backing_out_of_a_doorway_does_not_cross_it():
    sim = make()
    sim.set_pose(3.9, 2.0, 0.0)
    drive(sim, 0.5, 0.0, 4)                                     # centre just past the line
    assert sim.pose[0] == pytest.approx(4.1) and sim.doors_crossed == 0
    drive(sim, -0.5, 0.0, 8)                                    # and back again
    assert sim.pose[0] == pytest.approx(3.7) and sim.doors_crossed == 0
    assert sim.doors_closed == (False, False)
    drive(sim, 0.5, 0.0, 14)
    assert sim.doors_crossed == 1 and sim.doors_closed == (True, False)


def test_the_last_door_completes_the_episode_at_its_crossing_time():
    sim = make()
    _through_first_door(sim)
    sim.set_pose(7.02, 2.0, 0.0)
    t0 = sim.time
    while not sim.done:
        sim.step(0.5, 0.0)
    assert sim.completed and sim.doors_crossed == 2
    # the centre from 7.02 past 8.25 (the disc clear of the line x = 8) at 0.05 m per step
    assert sim.time - t0 == pytest.approx(2.5, abs=1e-9)
    with pytest.raises(RuntimeError, match="reset"):
        sim.step(0.1, 0.0)
    sim.reset()
    assert sim.doors_crossed == 0 and sim.doors_closed == (False, False) and not sim.done
    assert sim.range_scan(np.array([0.0]), 10.0)[0] == pytest.approx(9.0, abs=1e-9)   # doors open again


def test_the_time_limit_ends_an_incomplete_episode():
    sim = make(time_limit=2.0)
    n = 0
    while not sim.done:
        sim.step(0.0, 0.3)
        n += 1
    assert n == 20 and not sim.completed and sim.time == pytest.approx(2.0)


def test_camera_sightings():
    sim = make()
    sim.set_pose(1.0, 2.0, 0.0)
    m = sim.visible_markers(math.radians(60), 8.0)[0]
    assert m.marker == 0 and m.bearing == pytest.approx(0.0, abs=1e-12) and m.distance == pytest.approx(3.0)
    # the square's near and far corners: (3.75, 2 +- 0.25) and (4.25, 2 +- 0.25); widest = near ones
    assert m.angular_width == pytest.approx(2 * math.atan2(0.25, 2.75), abs=1e-12)
    assert m.angular_height == pytest.approx(2 * math.atan2(0.25, 3.0), abs=1e-12)
    # the second door's marker lies straight on behind the first doorway: also seen, further
    sim.set_pose(2.0, 2.0, 0.0)
    seen = sim.visible_markers(math.radians(60), 8.0)
    assert [s.marker for s in seen] == [0, 1]
    assert seen[1].angular_height == pytest.approx(2 * math.atan2(0.15, 6.0), abs=1e-12)
    # out of range, out of the field of view, hidden by a wall
    assert [s.marker for s in sim.visible_markers(math.radians(60), 4.0)] == [0]
    sim.set_pose(2.0, 2.0, math.pi / 2)
    assert sim.visible_markers(math.radians(60), 8.0) == []
    sim.set_pose(2.0, 3.5, 0.0)                                  # marker 1 behind the wall x = 4
    assert [s.marker for s in sim.visible_markers(math.radians(170), 8.0)] == [0]
    _through_first_door(sim)
    sim.set_pose(4.5, 3.5, 0.0)                                  # the obstacle at (6, 2.8) hides marker 1
    assert sim.visible_markers(math.radians(170), 8.0) == []
    sim.set_pose(4.5, 2.0, 0.0)
    assert [s.marker for s in sim.visible_markers(math.radians(170), 8.0)] == [1]


def test_camera_and_scanner_offsets():
    sim = make()
    sim.set_pose(1.0, 3.5, math.pi / 2)                          # facing north
    # a sensor 0.2 m ahead of the centre sees the wall y = 4 0.2 m closer
    assert sim.range_scan(np.array([0.0]), 8.0, offset=(0.2, 0.0))[0] == pytest.approx(0.3, abs=1e-9)
    # one origin per bearing: 0.2 m to the left and right, looking outwards
    r = sim.range_scan(np.array([math.pi / 2, -math.pi / 2]), 8.0, offset=np.array([[0, 0.2], [0, -0.2]]))
    assert r == pytest.approx([0.8, 2.8], abs=1e-9)
    with pytest.raises(ArbiterInputError, match="offset"):
        sim.range_scan(np.array([0.0, 1.0]), 8.0, offset=np.zeros((3, 2)))
    sim.set_pose(1.0, 2.0, 0.0)
    m = sim.visible_markers(math.radians(60), 8.0, offset=(0.0, 0.5))[0]
    assert m.bearing == pytest.approx(math.atan2(-0.5, 3.0), abs=1e-12)


def test_actuation_noise_is_deterministic_by_seed():
    def path(seed, noise=0.1):
        sim = make(actuation_noise=noise)
        sim.reset(seed=seed)
        out = []
        for k in range(40):
            sim.step(0.4, 0.3 * math.sin(k / 5))
            out.append(sim.pose)
        return out
    assert path(5) == path(5)
    assert path(5) != path(6)
    assert path(5, 0.0) == path(6, 0.0)                         # without noise the seed is irrelevant
    assert path(5, 0.0) != path(5)


def test_options_are_validated():
    with pytest.raises(ArbiterInputError, match="time_limit"):
        make(time_limit=0)
    with pytest.raises(ArbiterInputError, match="actuation_noise"):
        make(actuation_noise=-1)
    with pytest.raises(ArbiterInputError, match=r"two_rooms.yaml: start: the robot \(radius 1.2 m\)"):
        make(robot_radius=1.2)
    with pytest.raises(ArbiterInputError, match="narrower than the robot"):
        make(robot_radius=0.65)
    with pytest.raises(ArbiterInputError, match="finite"):
        make().step(float("nan"), 0.0)
    with pytest.raises(ArbiterInputError, match="overlap"):
        make().set_pose(0.1, 2.0, 0.0)


def test_registry_opens_worlds_by_name_and_file(tmp_path):
    reg = get_registry()
    sim = reg.open_world("M1", robot_radius=0.25, time_limit=100.0)
    assert sim.name == "M1" and sim.time_limit == 100.0 and sim.n_doors == 5
    with pytest.raises(ArbiterInputError, match="unknown parameter 'noise'"):
        reg.open_world("M2", noise=0.1)
    import yaml
    path = tmp_path / "rooms.yml"
    path.write_text(yaml.safe_dump(TWO_ROOMS))
    sim = reg.open_world(str(path), actuation_noise=0.05)
    assert sim.name == "two-rooms" and sim.actuation_noise == 0.05
    with pytest.raises(ArbiterInputError, match="unknown parameter 'speed'"):
        reg.open_world(str(path), speed=1)
    assert M1().world_map().name == "M1"


def test_placed_with_doors_closed_it_senses_as_if_it_had_crossed_them():
    from arbiter_core.protocols import DoorStates, Placement
    sim = make()
    assert isinstance(sim, DoorStates) and isinstance(sim, Placement)
    crossed = make()
    crossed.set_pose(3.0, 2.0, 0.0)
    _through_first_door(crossed)
    pose, doors = crossed.pose, crossed.doors_closed
    sim.place(pose, doors)
    assert sim.pose == pytest.approx(pose) and sim.doors_closed == (True, False) and sim.doors_crossed == 1
    np.testing.assert_array_equal(sim.range_scan(LASER, 8.0), crossed.range_scan(LASER, 8.0))
    assert [m.marker for m in sim.visible_markers(math.radians(60), 8.0)] == \
        [m.marker for m in crossed.visible_markers(math.radians(60), 8.0)]
    sim.place(pose, (False, False))  # the door open again: the ray behind passes the doorway
    assert sim.range_scan(np.array([math.pi]), 8.0)[0] > crossed.range_scan(np.array([math.pi]), 8.0)[0]
    with pytest.raises(ArbiterInputError, match="doors_closed: expected 2 values, got 1"):
        sim.place(pose, (True,))
