"""ROS 2 messages out (arbiter export) and in (arbiter drive), read back by rosbags."""
from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mcap_ros2")
pytest.importorskip("rosbags")

from rosbags.highlevel import AnyReader  # noqa: E402

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core import get_registry  # noqa: E402
from arbiter_core.cli import main  # noqa: E402
from arbiter_core.episode import Episode  # noqa: E402
from arbiter_core.experiments import RUNS_FILE, load_builtin_paratope, load_experiment, read_runs, run_experiment  # noqa: E402,E501
from arbiter_ros2 import messages as m  # noqa: E402
from arbiter_ros2.bags import McapOut  # noqa: E402
from arbiter_ros2.decisions import drive_bag  # noqa: E402

from ros2_robot import ScriptedRobot, write_rosbag2  # noqa: E402

ROBOT = "pioneer3dx"
TINY = """\
name: tiny
seed: 3
robot: pioneer3dx
time_limit: 20
systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
stages:
  - {name: m1, world: M1, systems: [I_D], runs: {D1: 1}}
report: {trajectories: 0, plots: false}
"""
TYPES = {"/scan": "sensor_msgs/msg/LaserScan", "/odom": "nav_msgs/msg/Odometry", "/tf": "tf2_msgs/msg/TFMessage",
         "/tf_static": "tf2_msgs/msg/TFMessage", "/cmd_vel": "geometry_msgs/msg/Twist",
         "/maze": "visualization_msgs/msg/MarkerArray", "/arbiter/state": "std_msgs/msg/String",
         **{f"/sonar/{k}": "sensor_msgs/msg/Range" for k in range(8)}}


def decode(path: Path) -> dict[str, list]:
    """topic -> [(log time, message)] read by rosbags (not by our writer)."""
    out: dict[str, list] = {}
    with AnyReader([path]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    out["__types__"] = types  # type: ignore[assignment]
    return out


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export")
    (tmp / "tiny.yaml").write_text(TINY)
    out = tmp / "out"
    run_experiment(load_experiment(tmp / "tiny.yaml"), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda s: None)
    rec = read_runs(out / RUNS_FILE)[0]
    with np.load(out / rec["trace"]) as z:
        trace = {k: z[k] for k in z.files}
    return out, rec, trace


def test_export_is_read_back_by_rosbags(results, tmp_path):
    out, rec, trace = results
    path = tmp_path / "run.mcap"
    assert main(["export", str(out), "I_D/D1", "-o", str(path)]) == 0
    got = decode(path)
    assert got.pop("__types__") == TYPES
    n = rec["iterations"]
    assert n == len(trace["time"]) == 40
    counts = Counter({t: len(v) for t, v in got.items()})
    assert counts == Counter({**{t: n for t in TYPES}, "/tf_static": 1, "/maze": 1})
    for topic, msgs in got.items():
        stamps = [t for t, _ in msgs]
        assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps), topic
    assert [t for t, _ in got["/scan"]] == [int(round(0.5e9 * k)) for k in range(n)]
    scan = got["/scan"][7][1]
    assert len(scan.ranges) == 181 and scan.angle_min == pytest.approx(-math.pi / 2)
    sim = get_registry().open_world("M1")
    sim.set_pose(float(trace["x"][7]), float(trace["y"][7]), float(trace["theta"][7]))
    want = sim.range_scan(np.linspace(-math.pi / 2, math.pi / 2, 181), 8.0, offset=(0.15, 0.0))
    assert np.allclose(scan.ranges, want, atol=1e-4)
    odom = got["/odom"][7][1].pose.pose
    assert (odom.position.x, odom.position.y) == pytest.approx((trace["x"][7], trace["y"][7]), abs=1e-6)
    states = [json.loads(s.data) for _, s in got["/arbiter/state"]]
    assert [s["chosen_index"] for s in states] == trace["chosen"].tolist()
    assert all(len(s["concentrations"]) == 16 for s in states)
    walls = got["/maze"][0][1].markers[0]
    assert walls.ns == "walls" and len(walls.points) == 2 * 17


def test_export_bad_run_id_is_one_line_and_writes_nothing(results, tmp_path, capsys):
    out, _, _ = results
    path = tmp_path / "x.mcap"
    assert main(["export", str(out), "no-such-run", "-o", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no run id 'no-such-run'" in err[0]
    assert not path.exists() and not list(tmp_path.iterdir())


def test_mcap_out_leaves_nothing_when_writing_fails(tmp_path):
    path = tmp_path / "half.mcap"
    with pytest.raises(RuntimeError):
        with McapOut(path) as out:
            out.write("/cmd_vel", m.TYPES["/cmd_vel"], 0, m.twist(0.1, 0.0))
            raise RuntimeError("boom")
    assert not list(tmp_path.iterdir())


# -- drive --------------------------------------------------------------------------------------

P = load_builtin_paratope("D2")


_RUNS: dict[str, tuple] = {}


def scripted_run(arbiter: str, tmp_path_factory) -> tuple:
    """The closed loop of ``arbiter`` on the scripted robot, and the bag (rosbag2, written by
    rosbags: MCAP storage for R8, SQLite for idiotypic) of what the robot published."""
    if arbiter not in _RUNS:
        robot = ScriptedRobot(time_limit=12.0)
        res = Episode(robot, arbiter, P, 21, robot=ROBOT).run()
        bag = tmp_path_factory.mktemp("bag") / "robot"
        write_rosbag2(bag, robot.log, storage="mcap" if arbiter == "R8" else "sqlite3")
        _RUNS[arbiter] = (arbiter, res, robot, bag)
    return _RUNS[arbiter]


@pytest.fixture(scope="module", params=["R8", "idiotypic"])
def closed_loop(request, tmp_path_factory):
    return scripted_run(request.param, tmp_path_factory)


@pytest.fixture(scope="module")
def r8(tmp_path_factory):
    return scripted_run("R8", tmp_path_factory)


def test_drive_on_the_robots_bag_decides_as_the_closed_loop(closed_loop):
    arbiter, res, robot, bag = closed_loop
    drive = drive_bag(bag, arbiter=arbiter, paratope=P, seed=21, robot=ROBOT)
    assert len(drive.records) == res.iterations == 24
    fields = lambda r: (r.presenting, r.dominant, r.alpha, r.chosen, r.tau, r.stalled, r.S1, r.concentrations)  # noqa: E731
    assert [fields(r) for r in drive.records] == [fields(r) for r in res.trace]
    assert drive.commands == robot.commands
    assert len({r.chosen for r in res.trace}) > 1     # the decisions are not trivial


def test_drive_cli_writes_commands_and_states(closed_loop, tmp_path, capsys):
    arbiter, res, robot, bag = closed_loop
    out = tmp_path / "decisions.mcap"
    csv = tmp_path / "P.csv"
    np.savetxt(csv, P, delimiter=",")
    assert main(["drive", str(bag), "-o", str(out), "--robot", ROBOT, "--arbiter", arbiter, "--paratope", str(csv),
                 "--seed", "21"]) == 0
    got = decode(out)
    assert got.pop("__types__") == {"/cmd_vel": "geometry_msgs/msg/Twist", "/arbiter/state": "std_msgs/msg/String"}
    assert [(t, c.linear.x, c.angular.z) for t, c in got["/cmd_vel"]] == \
        [(t, pytest.approx(v), pytest.approx(w)) for t, v, w in robot.commands]
    states = [json.loads(s.data) for _, s in got["/arbiter/state"]]
    assert [s["chosen_index"] for s in states] == [r.chosen for r in res.trace]
    assert "24 iterations" in capsys.readouterr().out


def test_drive_window_and_topic_mapping(r8, tmp_path):
    arbiter, res, robot, bag = r8
    renamed = tmp_path / "renamed"
    write_rosbag2(renamed, [(t, "/front_laser" if topic == "/scan" else topic, ty, msg)
                            for t, topic, ty, msg in robot.log])
    drive = drive_bag(renamed, arbiter=arbiter, paratope=P, seed=21, robot=ROBOT, topics={"scan": "/front_laser"},
                      start=1.0, end=6.0)
    assert len(drive.records) == 10 and drive.records[0].time == 0.0
    assert drive.commands[0][0] == 1_000_000_000


# -- drive: bad input ------------------------------------------------------------------------

def drive_cli(args, capsys) -> str:
    assert main(["drive", "--robot", ROBOT, *map(str, args)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_missing_topic_names_the_topics_present(r8, tmp_path, capsys):
    _, _, robot, _ = r8
    bag = tmp_path / "noscan"
    write_rosbag2(bag, [e for e in robot.log if e[1] != "/scan"])
    out = tmp_path / "d.mcap"
    err = drive_cli([bag, "-o", out], capsys)
    assert "no topic '/scan' for the scan input" in err and "/odom (nav_msgs/msg/Odometry)" in err
    assert "--topics scan=" in err and not out.exists()


def test_wrong_type_and_empty_bag(r8, tmp_path, capsys):
    _, _, robot, _ = r8
    bag = tmp_path / "wrong"
    write_rosbag2(bag, [e if e[1] != "/odom" else (e[0], "/odom", m.TYPES["/cmd_vel"], m.twist(0, 0))
                        for e in robot.log])
    err = drive_cli([bag, "-o", tmp_path / "d.mcap"], capsys)
    assert "'/odom' (odom): expected nav_msgs/msg/Odometry, the bag has geometry_msgs/msg/Twist" in err
    empty = tmp_path / "empty.mcap"
    with McapOut(empty):
        pass
    assert "the bag is empty" in drive_cli([empty, "-o", tmp_path / "d.mcap"], capsys)
    assert "bag not found" in drive_cli([tmp_path / "nothing.mcap", "-o", tmp_path / "d.mcap"], capsys)
    assert not (tmp_path / "d.mcap").exists()


def _rescan(log, n: int, fov_deg: float):
    """The log with every scan replaced by ``n`` beams over ``fov_deg`` of the same ranges, interpolated."""
    out = []
    for t, topic, ty, msg in log:
        if topic == "/scan":
            old = np.linspace(-math.pi / 2, math.pi / 2, len(msg["ranges"]))
            half = math.radians(fov_deg) / 2
            new = np.linspace(-half, half, n)
            msg = m.laser_scan(t, np.interp(new, old, msg["ranges"]), angle_min=-half, angle_max=half, range_max=8.0)
        out.append((t, topic, ty, msg))
    return out


def test_scan_beam_mismatch_is_resampled_or_refused(r8, tmp_path, capsys):
    arbiter, res, robot, _ = r8
    fine = tmp_path / "fine"
    write_rosbag2(fine, _rescan(robot.log, 361, 180.0))
    drive = drive_bag(fine, arbiter=arbiter, paratope=P, seed=21, robot=ROBOT)
    assert len(drive.records) == 24
    agree = np.mean([a.dominant == b.dominant for a, b in zip(drive.records, res.trace)])
    assert agree > 0.8
    err = drive_cli([fine, "-o", tmp_path / "d.mcap", "--no-resample", "--arbiter", arbiter], capsys)
    assert "the scan has 361 beams over [-90.00, 90.00] deg, the laser model has 181 beams" in err
    narrow = tmp_path / "narrow"
    write_rosbag2(narrow, _rescan(robot.log, 91, 90.0))
    err = drive_cli([narrow, "-o", tmp_path / "d.mcap"], capsys)
    assert "91 beams over [-45.00, 45.00] deg, which does not cover the field of view" in err
    assert not (tmp_path / "d.mcap").exists()


def test_bad_drive_options(r8, tmp_path, capsys):
    _, _, _, bag = r8
    out = tmp_path / "d.mcap"
    assert "--topics: expected ROLE=/topic" in drive_cli([bag, "-o", out, "--topics", "laser=/x"], capsys)
    assert "bag window is empty" in drive_cli([bag, "-o", out, "--start", "5", "--end", "4"], capsys)
    assert "--params: expected a mapping" in drive_cli([bag, "-o", out, "--params", "3"], capsys)
    assert "unknown paratope 'D9'" in drive_cli([bag, "-o", out, "--paratope", "D9"], capsys)
    assert not out.exists()


def test_live_feed_decides_as_the_bag(r8):
    """The live path (messages fed as they arrive, an iteration at a time, commands through
    on_command) on the robot's messages: the same decisions as drive_bag on its bag."""
    from arbiter_ros2.bags import read_bag
    from arbiter_ros2.drive import LiveFeed

    arbiter, res, robot, bag = r8
    feed = LiveFeed(robot=ROBOT)
    msgs = read_bag(bag).messages
    role = lambda topic: topic[1:].replace("/", "") if topic.startswith("/sonar") else topic[1:]  # noqa: E731
    pending = iter(msgs)
    nxt = next(pending)
    def feed_until(t_ns):
        nonlocal nxt
        while nxt is not None and nxt.t_ns <= t_ns:
            feed.feed(role(nxt.topic), nxt.t_ns, nxt.msg)
            nxt = next(pending, None)
    feed_until(0)
    sent = []
    world = feed.world(on_command=lambda t, v, w: sent.append((t, v, w)))
    ep = Episode(world, arbiter, P, 21, robot=ROBOT)
    for k in range(res.iterations):
        feed_until(int(round((k + 1) * 0.5e9)))
        ep.step()
    assert [(r.chosen, r.tau) for r in ep.trace] == [(r.chosen, r.tau) for r in res.trace]
    assert sent == robot.commands


def test_export_without_the_extra_names_it_in_one_line(results):
    import subprocess
    import sys
    out, _, _ = results
    code = ("import sys; sys.modules['mcap_ros2'] = None; sys.modules['mcap_ros2.writer'] = None; "
            "from arbiter_core.cli import main; "
            f"sys.exit(main(['export', {str(out)!r}, 'I_D', '-o', {str(out / 'x.mcap')!r}]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install -e '.[ros2]'" in lines[0], lines
    assert not (out / "x.mcap").exists()
