"""Each fused part against the component it stands for, piece by piece, on random inputs:
the maze's world functions against MazeSim, the Pioneer's sensors, detector, antibodies and
RL scores against theirs, the TurtleBot3's LDS-01 against its sensor, the arbiters'
selections against theirs."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import arbiter_core as ac
from arbiter_core import fused, kernels
from arbiter_core.episode import Episode
from arbiter_core.experiments import load_builtin_paratope
from arbiter_core.geometry import hypot
from arbiter_core.robotkit import fused as model
from arbiter_core.robotkit import fused_sensing as sensing
from arbiter_maze import fused as maze_fused
from arbiter_pioneer import fused as pioneer_fused
from arbiter_turtlebot3 import fused as tb3_fused

pytestmark = pytest.mark.skipif(not kernels.numba_present(), reason="numba is not installed: no fused parts")
P1 = load_builtin_paratope("D1")


def parts(arbiter="idiotypic", seed=1, robot="pioneer3dx", **options):
    with kernels.running("numba", fused=True):
        ep = Episode("M1", arbiter, P1, seed, time_limit=1e6, robot=robot, **options)
        found = fused.parts(ep)
    assert found is not None
    return ep, found


def pose(W):
    f = W[0]
    return (f[maze_fused.X], f[maze_fused.Y], f[maze_fused.TH])


def set_pose(W, p):
    W[0][[maze_fused.X, maze_fused.Y, maze_fused.TH]] = p


def doors_closed(W):
    i = W[1]
    return tuple(W[2][i[maze_fused.CLOSED]:i[maze_fused.CLOSED] + i[maze_fused.K]].tolist())


def call(fn, world, robot=None):
    """``fn`` compiled with the world part's (and the robot part's) functions bound (as the
    fused loop links it)."""
    return kernels.compiled(fn, {**world.functions, **(robot.functions if robot else {})})


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-2.0, 2.0), st.floats(-3.0, 3.0)), min_size=1, max_size=80),
       st.sampled_from([0.0, 0.1]))
def test_the_world_part_steps_and_senses_as_the_simulator(commands, noise):
    ep, (world, robot, _) = parts(world_options={"actuation_noise": noise})
    ref, _ = parts(world_options={"actuation_noise": noise})
    sim, W = ref.sim, world.state
    step, scan = call(maze_fused.world_step, world), call(maze_fused.world_scan, world)
    cast_from, markers = call(maze_fused.world_cast_from, world), call(maze_fused.world_markers, world)
    laser, sonar, camera = ref.sensors["laser"], ref.sensors["sonar"], ref.sensors["camera"]
    plan = world.offers["scan_plan"](laser.geometry.bearings)
    out, raw, rows = np.empty(laser.geometry.n), np.empty(len(sonar._all_bearings)), np.empty((5, 5))
    for v, w in commands:
        assert step(W, v, w) == sim.step(v, w)
        assert pose(W) == sim.pose and W[0][maze_fused.ODO] == sim.odometer
        assert doors_closed(W) == sim.doors_closed
        scan(W, plan, 0.15, 0.0, 8.0, out)
        assert np.array_equal(out, sim.range_scan(laser.geometry.bearings, 8.0, offset=(0.15, 0.0)))
        cast_from(W, sonar._all_bearings, sonar._all_origins, 5.0, raw)
        assert np.array_equal(raw, sim.range_scan(sonar._all_bearings, 5.0, offset=sonar._all_origins))
        n = markers(W, camera._hfov, 8.0, 0.0, 0.0, rows)
        seen = sim.visible_markers(camera._hfov, 8.0)
        assert [tuple(r) for r in rows[:n].tolist()] == [
            (s.marker, s.bearing, s.distance, s.angular_width, s.angular_height) for s in seen]
        if sim.done:
            break


@settings(max_examples=300, deadline=None)
@given(st.floats(-50.0, 50.0), st.floats(-50.0, 50.0))
def test_hypot_is_cpythons(x, y):
    assert kernels.compiled(hypot)(x, y) == math.hypot(x, y) == hypot(x, y)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 400), st.integers(0, 2**32 - 1))
def test_numpy_sum_adds_as_numpy_does(n, seed):
    a = np.random.default_rng(seed).random(n) * 10.0
    assert kernels.compiled(sensing.numpy_sum)(a) == a.sum()


poses = st.tuples(st.floats(0.5, 20.5), st.floats(0.5, 11.5), st.floats(-math.pi, math.pi))


def place(ep, pose):
    """``ep``'s robot at ``pose`` if it fits there (else None): the Python readings there."""
    try:
        ep.sim.set_pose(*pose)
    except ac.ArbiterInputError:
        return None
    return {name: s.read(ep.sim) for name, s in ep.sensors.items()}


@settings(max_examples=60, deadline=None)
@given(poses, poses, st.integers(0, 15), st.booleans(), st.integers(0, 1), st.floats(0.0, 0.02),
       st.floats(0.0, 1.2),
       st.sampled_from(["grew", "grew_not_reversing", "grew_by_margin", "cleared", "grew_reverse_centre_only"]),
       st.sampled_from(["distance", "distance_no_object", "distance_zav"]),
       st.sampled_from(["moved", "moved_clear"]), st.sampled_from(["marker_progress", "marker_approach"]))
def test_the_robot_part_reads_detects_commands_and_scores_as_the_components(
        first, second, chosen, collided, doors, moved, travelled, object_rule, open_rule, stall_rule, marker_rule):
    from arbiter_pioneer.odometry import Odometry
    rl = {"object_rule": object_rule, "open_rule": open_rule, "stall_rule": stall_rule, "marker_rule": marker_rule}
    ep, (world, robot, _) = parts(seed=7, components={"pioneer-rl": rl})
    R, W = robot.state, world.state
    reads = [call(f, world, robot) for f in (pioneer_fused.laser_read, sensing.camera_read, sensing.odometry_read)]
    detect, command = call(model.detect, world, robot), call(model.robot_command, world, robot)
    score = call(model.robot_score, world, robot)
    laser = ep.sensors["laser"]
    n = laser.geometry.n
    ranges, metrics = fused.fview(R, sensing.RANGES, 3 * n).reshape(3, n), sensing.metrics(R)
    noise = fused.fview(R, pioneer_fused.NOISE, 128 * n).reshape(128, n)

    def both_read(pose, slot):
        """The Python readings at ``pose`` and the fused reads into ``slot``, from the same noise row."""
        readings = place(ep, pose)
        if readings is None:
            return None
        laser._k = 0
        noise[...] = laser._noise
        R[1][pioneer_fused.NOISE_K] = 0
        readings["laser"] = laser.read(ep.sim)
        set_pose(W, ep.sim.pose)
        for read in reads:
            read(R, W, slot)
        return readings

    before = both_read(first, 0)
    if before is None:
        return
    scan = before["laser"]
    assert ranges[0].tolist() == scan.ranges.tolist()
    assert tuple(metrics[0, :5]) == (scan.z_min, scan.z_av, scan.z_min_index, scan.z_max_bearing,
                                     scan.z_min_bearing)
    blobs = before["camera"].blobs
    assert R[1][sensing.N_BLOBS] == len(blobs)
    assert [tuple(r) for r in sensing.blobs(R)[0][:len(blobs)].tolist()] == [
        (b.marker, b.bearing, b.area, b.distance) for b in blobs]
    previous = before["odometry"].total - moved
    ep.detector._prev = R[0][sensing.PREV] = previous
    pres = ep.detector.detect(before)
    detect(R, W)
    presenting = fused.bview(R, sensing.PRESENTING, 8)
    assert set(np.flatnonzero(presenting).tolist()) == pres.presenting
    assert R[1][sensing.DOMINANT] == pres.dominant
    assert command(R, W, chosen, 0) == ep.antibodies[chosen].command(before)
    after = both_read(second, 1)
    if after is None:
        return
    after["odometry"] = Odometry(before["odometry"].total + travelled)
    metrics[1, sensing.TOTAL] = after["odometry"].total
    outcome = ac.IterationOutcome(chosen, collided, doors, travelled, 0.5)
    assert score(R, chosen, collided, doors, travelled, 0.5, pres.dominant) == \
        ep.reinforcer.score(before, after, pres, outcome)


@settings(max_examples=40, deadline=None)
@given(st.lists(poses, min_size=1, max_size=6), st.sampled_from([0.0, 1.0, 3.0]), st.integers(0, 2**32 - 1),
       st.booleans())
def test_the_turtlebot3_part_reads_its_lds_as_the_sensor(where, noise_scale, seed, camera):
    """The LDS-01 read (the 360 beams cast densely, their noise, the half ahead's metrics and
    the rear arc's E_av) against :meth:`LdsSensor.read` from the same generator, and the camera."""
    absent = () if camera else ("tb3-camera",)
    ep, (world, robot, _) = parts(robot="turtlebot3", absent=absent,
                                  components={"lds-01": {"noise_scale": noise_scale}})
    R, W = robot.state, world.state
    lds_read, camera_read = call(tb3_fused.lds_read, world, robot), call(sensing.camera_read, world, robot)
    lds = ep.sensors["lds-01"]
    n = lds.geometry.n
    ranges, metrics = fused.fview(R, sensing.RANGES, 3 * n).reshape(3, n), sensing.metrics(R)
    for pose in where:
        try:
            ep.sim.set_pose(*pose)
        except ac.ArbiterInputError:
            continue
        set_pose(W, ep.sim.pose)
        lds.reset(np.random.default_rng(seed))
        scan = lds.read(ep.sim)
        R = R[:3] + (np.random.default_rng(seed),)
        lds_read(R, W, 1)
        camera_read(R, W, 1)
        assert ranges[1].tolist() == scan.ranges.tolist()
        assert tuple(metrics[1, :5]) == (scan.z_min, scan.z_av, scan.z_min_index, scan.z_max_bearing,
                                         scan.z_min_bearing)
        assert fused.fview(R, tb3_fused.EAV, 3)[1] == scan.e_av
        blobs = ep.sensors["tb3-camera"].read(ep.sim).blobs if camera else ()
        assert R[1][sensing.N_BLOBS + 1] == len(blobs)


presentations = st.lists(st.sets(st.integers(0, 7), min_size=1, max_size=5), min_size=1, max_size=40)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["idiotypic", "R1", "R2", "R3", "R5", "R6", "R7", "R8", "R9", "rl-only", "table"]),
       presentations, st.integers(0, 2**32 - 1), st.data())
def test_the_arbiter_parts_select_as_the_arbiters(name, sequence, seed, data):
    params = {"policy": {0: 6, 1: 0, 2: 7, 3: 11, 4: 12, 5: [14, 15], 6: 3, 7: 13}} if name == "table" else {}
    ref, _ = parts(name, arbiter_params=params)
    ep, (_, _, arbiter) = parts(name, arbiter_params=params)
    select = kernels.compiled(arbiter.functions["arbiter_select"])
    rng = np.random.default_rng(seed)
    P = rng.uniform(0.0, 1.0, (16, 8))
    P[rng.random((16, 8)) < 0.2] = 0.0
    for net in (ref.network, ep.network):
        net.paratope[:] = P
    ref_rng, fused_rng = np.random.default_rng(seed + 1), np.random.default_rng(seed + 1)
    C = ep.network.concentrations
    for presenting in sequence:
        dominant = data.draw(st.sampled_from(sorted(presenting)))
        tau = data.draw(st.sampled_from([None, 0.1, -0.1]))
        ref.network.last_tau = tau
        pres = ac.Presentation(presenting, dominant)
        want = ref.arbiter.select(ref.network, pres, ref_rng)
        S1 = ac.strength_of_match(P, pres)
        mask = np.zeros(8, dtype=np.bool_)
        mask[sorted(presenting)] = True
        alpha, chosen, status = select(arbiter.state, P, ep.network.idiotope, C, S1, dominant, mask,
                                       np.nan if tau is None else tau, fused_rng)
        assert (status, alpha, chosen) == (0, want.alpha, want.chosen)
        assert np.array_equal(C, ref.network.concentrations)
    assert ref_rng.random() == fused_rng.random()
