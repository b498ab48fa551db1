"""The IR-SIM backend (sims/arbiter_irsim) through the registry, with the real Pioneer plugin."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("irsim")

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core import ArbiterInputError, get_registry  # noqa: E402
from arbiter_core.episode import run_episode  # noqa: E402
from arbiter_core.experiments import RUNS_FILE, load_builtin_paratope, load_experiment, read_runs, run_experiment  # noqa: E402,E501
from arbiter_core.views.report import build_report  # noqa: E402
from arbiter_core.testing import check_sensor  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: Poses in M1's first rooms, clear of every wall and obstacle.
POSES = [(1.5, 1.5, math.pi / 2), (3.0, 4.5, 0.3), (5.6, 2.2, -2.0), (8.5, 4.6, 3.0)]


@pytest.fixture(scope="module")
def worlds():
    reg = get_registry()
    return reg.open_world("irsim:M1"), reg.open_world("M1")


def sensor(name, **params):
    return get_registry().create("sensor", name, **params)


def test_irsim_world_is_the_maze_geometry(worlds):
    ir, maze = worlds
    a, b = ir.world_map(), maze.world_map()
    assert ir.name == "irsim:M1" and ir.n_doors == maze.n_doors == 5
    assert np.array_equal(a.walls, b.walls) and len(a.obstacles) == len(b.obstacles)
    assert a.start == b.start and ir.pose == maze.pose and ir.dt == maze.dt


def test_the_laser_passes_the_conformance_kit_on_irsim(worlds):
    check_sensor("laser", worlds[0], max_examples=5)
    check_sensor("sonar", worlds[0], max_examples=5)


@pytest.mark.parametrize("pose", POSES)
def test_irsim_lidar_and_our_laser_agree_on_a_static_scene(worlds, pose):
    """Same pose, same Pioneer sensors (noise off): IR-SIM's lidar2d and ray kernel against
    our ray caster. Both intersect the same segments exactly, so they agree to rounding."""
    ir, maze = worlds
    ir.set_pose(*pose)
    maze.set_pose(*pose)
    laser, sonar = sensor("laser", noise=0.0), sensor("sonar", lazy=False)
    got, want = laser.read(ir).as_array(), laser.read(maze).as_array()
    assert got.shape == (181,)
    assert np.allclose(got, want, atol=1e-9)
    assert np.allclose(sonar.read(ir).as_array(), sonar.read(maze).as_array(), atol=1e-9)
    cam = [(m.marker, round(m.bearing, 9)) for m in ir.visible_markers(math.radians(60), 10.0)]
    assert cam == [(m.marker, round(m.bearing, 9)) for m in maze.visible_markers(math.radians(60), 10.0)]


def test_the_laser_reads_irsims_own_lidar(worlds):
    ir, _ = worlds
    ir.set_pose(*POSES[1])
    scan = sensor("laser", noise=0.0).read(ir).as_array()
    ir.lidar.step(ir.robot.state[0:3])
    assert np.array_equal(scan, ir.lidar.range_data)


def test_a_door_closes_in_irsim_behind_the_robot():
    """Door 0 of M1 is the line x = 7, y 3.9..5.3: a ray along y = 4.6 passes it, then stops on it."""
    w = get_registry().open_world("irsim:M1")
    w.set_pose(6.2, 4.6, 0.0)
    ahead = w.range_scan(np.array([0.0]), 8.0)[0]
    assert ahead > 1.0
    for _ in range(40):
        assert not w.step(0.3, 0.0)
    assert w.doors_crossed == 1 and w.doors_closed[0]
    assert any(o.name == "door_0" for o in w.env.obstacle_list)
    back = w.range_scan(np.array([math.pi]), 8.0)[0]
    assert back == pytest.approx(w.pose[0] - 7.0, abs=1e-9)
    assert w.lidar_scan().min() > 0.0
    while not w.step(-0.3, 0.0):          # backing into the closed door stalls
        pass
    assert w.collided and w.pose[0] > 7.0 + w.robot_radius - 0.05
    w.reset()
    assert w.doors_crossed == 0 and not any(o.name == "door_0" for o in w.env.obstacle_list)


def test_contact_is_a_stall_and_the_robot_can_back_away():
    w = get_registry().open_world("irsim:M1")
    w.set_pose(0.6, 1.5, math.pi)         # facing the outer wall x = 0
    while not w.step(0.3, 0.0):
        pass
    stuck = w.pose
    odo = w.odometer
    assert w.step(0.3, 0.0) and w.pose == stuck and w.odometer == odo
    assert not w.step(-0.3, 0.0) and w.pose[0] > stuck[0]


def test_episodes_are_deterministic_by_seed():
    P = load_builtin_paratope("D2")
    a = run_episode("irsim:M1", "R8", P, 7, time_limit=10.0, robot="pioneer3dx")
    b = run_episode("irsim:M1", "R8", P, 7, time_limit=10.0, robot="pioneer3dx")
    assert [(r.pose, r.chosen) for r in a.trace] == [(r.pose, r.chosen) for r in b.trace]
    assert a.iterations == 20


def test_bad_irsim_world_names_and_options():
    reg = get_registry()
    with pytest.raises(ArbiterInputError, match="unknown world 'M9'"):
        reg.open_world("irsim:M9")
    with pytest.raises(ArbiterInputError, match="expected a world after"):
        reg.open_world("irsim:")
    with pytest.raises(ArbiterInputError, match="lidar_beams"):
        reg.open_world("irsim:M1", lidar_beams=0)
    with pytest.raises(ArbiterInputError, match="unknown parameter 'speed'"):
        reg.open_world("irsim:M1", speed=2)


def test_validate_without_the_extra_names_it_in_one_line():
    code = ("import sys; sys.modules['irsim'] = None; from arbiter_core.cli import main; "
            f"sys.exit(main(['validate', {str(ROOT / 'examples' / 'paper-irsim.yaml')!r}]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install -e '.[irsim]'" in lines[0] and "stages[0].world" in lines[0], lines


def test_reduced_paper_irsim_run_and_resume(tmp_path):
    """examples/paper-irsim.yaml cut to 2 systems x 2 runs in each maze, 15 s."""
    exp = load_experiment(ROOT / "examples" / "paper-irsim.yaml", overrides=[
        "time_limit=15", "stages.0.systems=[I_D, R9]", "stages.0.runs={D1: 1, D2: 1}",
        "stages.1.systems=[I_D, {best: [R9], in: m1}]", "stages.1.runs={D1: 1, D3: 1}", "report={trajectories: 0, plots: false}"])
    out = tmp_path / "out"
    summary = run_experiment(exp, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    recs = read_runs(out / RUNS_FILE)
    assert len(recs) == 8 and {r["world"] for r in recs} == {"irsim:M1", "irsim:M2"}
    assert all(r["T"] <= 15.0 + 1e-9 and r["iterations"] == 30 for r in recs)
    assert [(r["stage"], r["system"]) for r in summary["table5"]] == [
        ("m1", "I_D"), ("m1", "R9"), ("m2", "I_D"), ("m2", "R9")]
    lines = (out / RUNS_FILE).read_text().splitlines()
    (out / RUNS_FILE).write_text("\n".join(lines[:5]) + "\n")
    run_experiment(exp, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    strip = lambda rs: {r["run_id"]: {k: v for k, v in r.items() if k != "wall_time"} for r in rs}  # noqa: E731
    assert strip(read_runs(out / RUNS_FILE)) == strip(recs)


def test_dask_executor_matches_local_on_irsim(tmp_path):
    distributed = pytest.importorskip("distributed")
    exp = load_experiment(ROOT / "examples" / "paper-irsim.yaml", overrides=[
        "time_limit=5", "stages=[{name: m1, world: 'irsim:M1', systems: [I_D, R9], runs: {D1: 1}}]",
        "report={trajectories: 0, plots: false}"])
    local = tmp_path / "local"
    run_experiment(exp, local, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None,
                                  host="127.0.0.1", protocol="tcp://") as cluster:
        run_experiment(exp, tmp_path / "dask", executor=ExecutorSettings(kind="dask", address=cluster.scheduler_address),
                       progress=False, log=lambda m: None)
    strip = lambda d: {r["run_id"]: {k: v for k, v in r.items() if k != "wall_time"}  # noqa: E731
                       for r in read_runs(d / RUNS_FILE)}
    assert strip(tmp_path / "dask") == strip(local) and len(strip(local)) == 2


def test_set_pose_refuses_an_overlap(worlds):
    ir, _ = worlds
    ir.set_pose(*POSES[0])
    with pytest.raises(ArbiterInputError, match="would overlap geometry"):
        ir.set_pose(0.1, 1.5, 0.0)
    assert ir.pose == POSES[0]
