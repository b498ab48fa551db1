"""arbiter drive on real LaserScan conventions, with a TurtleBot3-style bag written by rosbags
(tests/tb3_bag.py): angles modulo 2 pi in either direction, REP 117 ranges, the laser's
mount from /tf_static, optional inputs, gaps and the window, no simulated noise on real data."""
from __future__ import annotations

import json
import math
import types

import numpy as np
import pytest

pytest.importorskip("mcap_ros2")
pytest.importorskip("rosbags")

from rosbags.highlevel import AnyReader  # noqa: E402

from arbiter_core import get_registry  # noqa: E402
from arbiter_core.cli import main  # noqa: E402
from arbiter_core.experiments import load_builtin_paratope  # noqa: E402
from arbiter_ros2 import messages as m  # noqa: E402
from arbiter_ros2.decisions import drive_bag  # noqa: E402
from arbiter_ros2.drive import real_sensors  # noqa: E402
from arbiter_ros2.frames import FrameTree, Mount  # noqa: E402
from arbiter_ros2.scans import ScanCodes, clean_ranges  # noqa: E402

from tb3_bag import write_tb3_bag  # noqa: E402

P = load_builtin_paratope("D1")
BURGER = "turtlebot3"


def decode(path):
    out = {}
    with AnyReader([path]) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return out


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("tb3")
    out = {}
    for storage in ("sqlite3", "mcap"):
        write_tb3_bag(root / storage, storage=storage)
        out[storage] = root / storage
    for order in ("cw", "upside-down"):
        write_tb3_bag(root / order, order=order)
        out[order] = root / order
    for name, kw in (("gap", {"gap": (5.0, 15.0)}), ("lidar", {"frame": "lidar"})):
        write_tb3_bag(root / name, **kw)
        out[name] = root / name
    return out


def run_cli(args, capsys):
    code = main([str(a) for a in args])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_a_turtlebot3_bag_drives_within_the_burgers_limits_and_sees_the_object_on_its_right(bags, storage, tmp_path,
                                                                                           capsys):
    out = tmp_path / "d.mcap"
    code, stdout, err = run_cli(["drive", bags[storage], "--robot", BURGER, "-o", out], capsys)
    assert code == 0, err
    notes = err.strip().splitlines()
    assert notes[0] == ("arbiter drive: note: robot 'turtlebot3' runs without sensor 'tb3-camera' (no /markers in "
                        "the bag): door marker seen never presents")
    assert "beams without a return (+inf" in notes[1] and "filled from their nearest beams" in notes[1]
    assert len(notes) == 2 and "40 iterations (20 s of bag time)" in stdout
    got = decode(out)
    cmds = [(c.linear.x, c.angular.z) for _, c in got["/cmd_vel"]]
    assert len(cmds) == 200 and all(abs(v) <= 0.22 + 1e-9 and abs(w) <= 2.84 for v, w in cmds)
    assert max(abs(v) for v, _ in cmds) > 0.1                   # it does drive
    states = [json.loads(s.data) for _, s in got["/arbiter/state"]]
    assert all("object right" in s["presenting"] for s in states)
    assert all(s["dominant"] == "object right" for s in states)
    assert all("door marker seen" not in s["presenting"] and "blocked behind" not in s["presenting"] for s in states)
    assert all(sorted(s) == sorted(m.STATE_FIELDS) for s in states)


@pytest.mark.parametrize("order", ["cw", "upside-down"])
def test_angles_either_way_round_and_a_flipped_mount_read_the_same_scene(bags, order):
    a = drive_bag(bags["sqlite3"], robot=BURGER, arbiter="idiotypic", paratope=P)
    b = drive_bag(bags[order], robot=BURGER, arbiter="idiotypic", paratope=P)
    key = lambda r: (r.presenting, r.dominant, r.alpha, r.chosen, r.tau)  # noqa: E731
    assert [key(r) for r in a.records] == [key(r) for r in b.records]
    assert a.commands == b.commands


def test_a_full_circle_covers_a_frontal_laser_and_a_moved_mount_is_reprojected(bags):
    drive = drive_bag(bags["mcap"], robot="pioneer3dx", arbiter="R8", paratope=P)
    assert len(drive.records) == 40
    assert any("sensor 'sonar'" in n and "blocked behind never presents" in n for n in drive.notes)
    assert any("sensor 'camera'" in n for n in drive.notes)
    # the Pioneer's laser sits 0.182 m ahead of the Burger's: the object, 0.17 m from base_scan at
    # -45 deg, is at (0.088, -0.12) in base_link, behind the Pioneer laser's half-plane (-118 deg
    # from its mount): no object antigen, and open space all round
    assert all(r.presenting == (3,) for r in drive.records)
    world = drive.world
    world.reset()
    ahead = world.range_scan(np.radians(np.linspace(-90, 90, 181)), 8.0, offset=(0.15, 0.0))
    assert ahead.min() > 0.55 and ahead[90] == pytest.approx(3.5 - 0.182)


def test_rep117_no_return_near_and_invalid_are_never_open_space_by_accident():
    msg = types.SimpleNamespace(ranges=[np.inf, -np.inf, np.nan, 0.0, 5.0, 1.0, 2.0, np.nan],
                                range_min=0.12, range_max=3.5)
    codes = ScanCodes()
    r = clean_ranges(msg, 3.5, codes)
    assert r.tolist() == [3.5, 0.12, 0.12, 0.12, 1.0, 1.0, 2.0, 2.0]         # invalid: the nearest measured beam
    assert (codes.no_return, codes.too_close, codes.invalid) == (1, 1, 4)
    none = types.SimpleNamespace(ranges=[np.nan, 0.0], range_min=0.12, range_max=3.5)
    assert clean_ranges(none, 3.5, codes) is None and codes.invalid_scans == 1


def test_the_mount_comes_from_tf_and_an_unknown_frame_is_one_line(bags, tmp_path, capsys):
    code, _, err = run_cli(["drive", bags["lidar"], "--robot", BURGER, "-o", tmp_path / "x.mcap"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "the scan: frame 'lidar' has no transform to 'base_link' in /tf_static or /tf" in err
    assert "(frames known: base_footprint, base_link, base_scan)" in err and "--laser-pose" in err
    assert not (tmp_path / "x.mcap").exists()
    base = drive_bag(bags["sqlite3"], robot=BURGER, paratope=P)
    for override in ({"laser_pose": (-0.032, 0.0, 0.0)}, {"laser_frame": "base_scan"}):
        other = drive_bag(bags["lidar"], robot=BURGER, paratope=P, **override)
        assert [r.chosen for r in other.records] == [r.chosen for r in base.records]


def test_mounts_compose_in_3d():
    tree = FrameTree.of([types.SimpleNamespace(transforms=[
        tf(("base_footprint", "base_link"), (0, 0, 0.01), (0, 0, 0, 1)),
        tf(("base_link", "laser"), (0.1, 0.2, 0.3), (0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4))),
        tf(("base_link", "flipped"), (0.0, 0.0, 0.0), (1, 0, 0, 0))])])
    mount = tree.mount("laser", "base_link")
    assert (mount.x, mount.y) == pytest.approx((0.1, 0.2))
    assert mount.bearings(np.array([0.0])) == pytest.approx([math.pi / 2])
    assert tree.mount("flipped", "base_link").bearings(np.array([0.3])) == pytest.approx([-0.3])
    assert tree.mount("laser", "base_footprint").x == pytest.approx(0.1) and tree.mount("nowhere", "base_link") is None
    assert Mount.planar(0, 0, math.pi).bearings(np.array([0.0]))[0] == pytest.approx(-math.pi)


def tf(frames, xyz, q):
    parent, child = frames
    return types.SimpleNamespace(header=types.SimpleNamespace(frame_id=parent), child_frame_id=child,
                                 transform=types.SimpleNamespace(
                                     translation=types.SimpleNamespace(x=xyz[0], y=xyz[1], z=xyz[2]),
                                     rotation=types.SimpleNamespace(x=q[0], y=q[1], z=q[2], w=q[3])))


def test_a_gap_is_one_line_or_with_skip_gaps_a_warning_and_a_window_left_out(bags, tmp_path, capsys):
    out = tmp_path / "g.mcap"
    code, _, err = run_cli(["drive", bags["gap"], "--robot", BURGER, "-o", out], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and not out.exists()
    assert "/scan has no message for 10.000 s (from 5.000 s to 15.000 s of the bag), longer than --max-gap 1 s" in err
    code, stdout, err = run_cli(["drive", bags["gap"], "--robot", BURGER, "--skip-gaps", "-o", out], capsys)
    assert code == 0 and "in 2 windows" in stdout
    assert "arbiter: warning: /scan has no message from 5.000 s to 15.000 s of the bag: that window is left out" in err
    stamps = [t for t, _ in decode(out)["/cmd_vel"]]
    assert stamps and not [t for t in stamps if 5.0e9 < t < 15.0e9]
    code, _, err = run_cli(["drive", bags["gap"], "--robot", BURGER, "--max-gap", "11", "-o", out], capsys)
    assert code == 0


def test_nothing_is_stamped_past_the_bag(bags, tmp_path, capsys):
    out = tmp_path / "e.mcap"
    code, _, err = run_cli(["drive", bags["sqlite3"], "--robot", BURGER, "--end", "50", "-o", out], capsys)
    assert code == 2 and "--end 50 s is outside the bag (every input has messages from 0.000 s to 20.000 s" in err
    code, stdout, err = run_cli(["drive", bags["sqlite3"], "--robot", BURGER, "--end", "50", "--skip-gaps",
                                 "-o", out], capsys)
    assert code == 0 and "--end 50 s is outside the bag" in err
    got = decode(out)
    assert max(t for t, _ in got["/cmd_vel"]) < 20e9 and max(t for t, _ in got["/arbiter/state"]) < 20e9
    code, _, err = run_cli(["drive", bags["sqlite3"], "--robot", BURGER, "--start", "-3", "-o", out], capsys)
    assert code == 2 and "--start -3 s is outside the bag" in err


def test_no_simulated_noise_on_real_data_unless_asked():
    reg = get_registry()
    quiet = real_sensors(reg, BURGER, {})["lds-01"]
    loud = real_sensors(reg, BURGER, {}, noise=True)["lds-01"]
    pioneer = real_sensors(reg, "pioneer3dx", {})
    assert quiet.noise_scale == 0.0 and loud.noise_scale == 1.0
    assert pioneer["laser"].noise == 0.0 and pioneer["sonar"].lazy is False
    assert real_sensors(reg, "pioneer3dx", {"laser": {"noise": 0.02}})["laser"].noise == 0.02


def test_noise_is_off_in_the_drive_and_on_with_the_flag(bags):
    a = drive_bag(bags["sqlite3"], robot=BURGER, arbiter="R8", paratope=P, seed=1)
    b = drive_bag(bags["sqlite3"], robot=BURGER, arbiter="R8", paratope=P, seed=1, noise=True)
    c = drive_bag(bags["sqlite3"], robot=BURGER, arbiter="R8", paratope=P, seed=1)
    assert [r.S1 for r in a.records] == [r.S1 for r in c.records]
    world = a.world
    world.reset()
    ranges = world.range_scan(real_sensors(get_registry(), BURGER, {})["lds-01"].bearings, 3.5, offset=(-0.032, 0))
    assert ranges[315] == pytest.approx(0.12) and ranges[0] == 3.5 and ranges[312] == pytest.approx(0.17)
    assert len(b.records) == len(a.records)


@pytest.mark.parametrize("topics, words", [
    (["scan=none"], "--topics scan=none: robot 'turtlebot3' cannot run without its laser"),
    (["markers=/blobs"], "no topic '/blobs' for the markers input"),
    (["laser=/x"], "--topics: expected ROLE=/topic or ROLE=none items"),
])
def test_bad_topics_are_one_line(bags, topics, words, tmp_path, capsys):
    code, _, err = run_cli(["drive", bags["sqlite3"], "--robot", BURGER, "--topics", *topics,
                            "-o", tmp_path / "t.mcap"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and words in err


def test_a_folder_without_metadata_and_params_errors_name_what_is_wrong(bags, tmp_path, capsys):
    folder = tmp_path / "copied"
    folder.mkdir()
    for f in bags["mcap"].glob("*.mcap"):
        (folder / f.name).write_bytes(f.read_bytes())
    code, _, err = run_cli(["drive", folder, "--robot", BURGER, "-o", tmp_path / "x.mcap"], capsys)
    assert code == 2 and "a rosbag2 directory needs its metadata.yaml, and this one has none" in err
    assert "give that file instead" in err
    code, _, err = run_cli(["drive", bags["mcap"], "--robot", BURGER, "--params", "{k1: 2", "-o",
                            tmp_path / "x.mcap"], capsys)
    assert code == 2 and err.startswith("arbiter drive: error: --params: expected a YAML mapping")
    code, _, err = run_cli(["drive", bags["mcap"], "--robot", BURGER, "--params", "{k2: 1.5}", "-o",
                            tmp_path / "x.mcap"], capsys)
    assert code == 2 and err.startswith("arbiter drive: error: --params '{k2: 1.5}': ") and "k2" in err


def test_the_pioneer_runs_without_its_sonar_and_camera_when_told(tmp_path, capsys):
    from ros2_robot import ScriptedRobot, write_rosbag2

    from arbiter_core.episode import Episode
    robot = ScriptedRobot(time_limit=6.0)
    Episode(robot, "R8", P, 3, robot="pioneer3dx", components={"laser": {"noise": 0.0}}).run()
    bag = tmp_path / "p"
    write_rosbag2(bag, robot.log)
    code, stdout, err = run_cli(["drive", bag, "--robot", "pioneer3dx", "--topics", "markers=none", "sonar=none",
                                 "-o", tmp_path / "d.mcap"], capsys)
    assert code == 0, err
    notes = [line for line in err.strip().splitlines() if "runs without" in line]
    assert notes == ["arbiter drive: note: robot 'pioneer3dx' runs without sensor 'camera' (--topics markers=none): "
                     "door marker seen never presents",
                     "arbiter drive: note: robot 'pioneer3dx' runs without sensor 'sonar' (--topics sonar=none): "
                     "blocked behind never presents"]
    states = [json.loads(s.data) for _, s in decode(tmp_path / "d.mcap")["/arbiter/state"]]
    assert len(states) == 12 and not {"door marker seen", "blocked behind"} & {a for s in states for a in s["presenting"]}


def test_the_robot_is_named_by_every_caller():
    from arbiter_core import run_episode
    from arbiter_core.experiments import ConfigError, parse_experiment
    with pytest.raises(TypeError, match="robot"):
        run_episode("M1", "R8", P, 0)
    with pytest.raises(TypeError, match="robot"):
        drive_bag("bag", paratope=P)
    with pytest.raises(ConfigError, match="missing required key 'robot'"):
        parse_experiment("systems: {A: R8}\nstages: [{name: s, world: M1, systems: [A], runs: {D1: 1}}]\n")
    with pytest.raises(SystemExit) as done:
        main(["drive", "bag", "-o", "x.mcap"])
    assert done.value.code == 2
