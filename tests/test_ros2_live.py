"""The live ROS 2 nodes over DDS (cyclonedds): ``arbiter node`` and ``arbiter sim-node`` as
separate processes on a random ROS domain, on loopback only; their messages' CDR bytes
against rosbags' own ROS 2 serializer."""
from __future__ import annotations

import json
import math
import signal
import sys
import time
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("cyclonedds.domain", reason="the live ROS 2 nodes need cyclonedds (extra ros2-live)")
pytest.importorskip("rosbags", reason="the CDR comparison needs rosbags (extra ros2)")

from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import float64  # noqa: E402
from cyclonedds.qos import Policy, Qos  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from arbiter_core import get_registry  # noqa: E402
from arbiter_core.cli import main  # noqa: E402
from arbiter_core.episode import Episode  # noqa: E402
from arbiter_core.errors import ArbiterInputError  # noqa: E402
from arbiter_core.experiments import load_builtin_paratope  # noqa: E402
from arbiter_ros2 import messages as m  # noqa: E402
from arbiter_ros2.live import dds_types, require_cyclonedds  # noqa: E402
from arbiter_ros2.live.dds_types import CLOCK_TYPE  # noqa: E402
from arbiter_ros2.live.graph import (CLOCK, DEFAULT, LOOPBACK_CONFIG, SENSOR_DATA, STATIC,  # noqa: E402
                                     Graph, dds_config, dds_topic, domain_id)
from arbiter_ros2.live.inputs import InputSpec, LiveSeries  # noqa: E402

from live_nodes import procs, ros_env  # noqa: E402,F401 - a random domain, no process left behind
from ros2_robot import ScriptedRobot, to_rosbags  # noqa: E402

STORES = {"humble": Stores.ROS2_HUMBLE, "jazzy": Stores.ROS2_JAZZY}


# -- CDR: every message type the nodes send or receive, against rosbags -----------------------

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
f32 = st.floats(allow_nan=False, width=32)
text = st.text(st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")), max_size=12)
t_ns = st.integers(0, 2 ** 31 * 1_000_000_000 - 1)
angle = st.floats(-math.pi, math.pi)


@st.composite
def scans(draw):
    ranges = draw(st.lists(f32 | st.just(math.inf), max_size=400))
    msg = m.laser_scan(draw(t_ns), ranges, angle_min=draw(angle), angle_max=draw(angle),
                       range_max=draw(st.floats(0.1, 100.0)), frame=draw(text), scan_time=draw(st.floats(0, 1)))
    msg["intensities"] = draw(st.lists(f32, max_size=5))
    return msg


@st.composite
def marker_arrays(draw):
    cubes = [m.sighting_marker(draw(t_ns), draw(st.integers(-2**31, 2**31 - 1)), draw(finite), draw(finite),
                               draw(finite), draw(finite)) for _ in range(draw(st.integers(0, 3)))]
    lines = m.segments_marker(draw(t_ns), draw(text), 0, np.array(draw(st.lists(finite, min_size=4, max_size=4))),
                              (1.0, 0.5, 0.25, 1.0))
    return m.marker_array([lines, *cubes])


MESSAGES = {
    "geometry_msgs/msg/Twist": st.builds(m.twist, finite, finite),
    "sensor_msgs/msg/LaserScan": scans(),
    "nav_msgs/msg/Odometry": st.builds(m.odometry, t_ns, finite, finite, angle, finite, finite),
    "tf2_msgs/msg/TFMessage": st.builds(lambda ts: m.tf_message(ts), st.lists(
        st.builds(m.transform, t_ns, text, text, finite, finite, angle), max_size=4)),
    "sensor_msgs/msg/Range": st.builds(lambda t, r, fr: m.sonar_range(t, r, frame=fr, field_of_view=0.5,
                                                                      min_range=0.1, max_range=5.0), t_ns, f32, text),
    "visualization_msgs/msg/MarkerArray": marker_arrays(),
    "std_msgs/msg/String": st.builds(lambda s: {"data": s}, st.text(max_size=200)),
    "rosgraph_msgs/msg/Clock": st.builds(lambda t: {"clock": m.stamp(t)}, t_ns),
}


@pytest.mark.parametrize("distro", sorted(STORES))
@pytest.mark.parametrize("ros_type", sorted(MESSAGES))
def test_cdr_bytes_equal_rosbags_serializer(ros_type, distro):
    store = get_typestore(STORES[distro])
    cls = dds_types.struct_type(ros_type, distro)

    @settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(MESSAGES[ros_type])
    def check(message):
        ours = dds_types.to_struct(cls, message).serialize()
        if ros_type == "sensor_msgs/msg/Range" and distro == "jazzy":
            message = {**message, "variance": 0.0}
        theirs = bytes(store.serialize_cdr(to_rosbags(store, ros_type, message), ros_type))
        assert ours == theirs
        assert cls.deserialize(theirs).serialize() == theirs

    check()


def test_every_type_has_ros2s_dds_name():
    for distro in dds_types.DISTROS:
        for ros_type, cls in dds_types.TYPES[distro].items():
            pkg, _, name = ros_type.split("/")
            assert cls.__idl_typename__.replace(".", "::") == f"{pkg}::msg::dds_::{name}_"
    assert dds_types.ros_name("geometry_msgs::msg::dds_::Twist_") == "geometry_msgs/msg/Twist"
    assert dds_types.ros_name("HelloWorld::Msg") == "HelloWorld::Msg"


# -- environment: domain, loopback, topic names ---------------------------------------------

def test_domain_and_discovery_range_come_from_ros_variables():
    assert domain_id({}) == 0 and domain_id({"ROS_DOMAIN_ID": " 42 "}) == 42
    for bad in ("-1", "233", "x"):
        with pytest.raises(ArbiterInputError, match=r"ROS_DOMAIN_ID: expected an integer 0\.\.232"):
            domain_id({"ROS_DOMAIN_ID": bad})
    assert dds_config({"ROS_LOCALHOST_ONLY": "1"}) == LOOPBACK_CONFIG
    assert dds_config({"ROS_AUTOMATIC_DISCOVERY_RANGE": "localhost"}) == LOOPBACK_CONFIG
    assert dds_config({"ROS_LOCALHOST_ONLY": "1", "CYCLONEDDS_URI": "file:///x.xml"}) is None
    assert dds_config({}) is None
    assert dds_topic("/cmd_vel") == "rt/cmd_vel" and dds_topic("scan") == "rt/scan"


def test_missing_cyclonedds_is_one_line_naming_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "cyclonedds.domain", None)
    with pytest.raises(ArbiterInputError, match=r"install the extra with: pip install -e '\.\[ros2-live\]'"):
        require_cyclonedds()


def test_live_series_serves_the_latest_at_or_before_and_knows_what_is_due():
    s = LiveSeries(InputSpec("scan", "/scan", "sensor_msgs/msg/LaserScan"))
    step = 100_000_000                                        # 10 Hz, in ns
    for k in range(100):
        s.add(k * step, k)
    assert s.at(50 * step + step // 2) == 50 and s.at(99 * step) == 99 and len(s.times) < 100
    assert s.add(99 * step, "again") and s.at(99 * step) == "again"    # the same step, published again
    assert not s.add(98 * step, "late") and s.at(99 * step) == "again"
    assert not s.due(99 * step + step // 2) and s.due(100 * step)


@pytest.mark.parametrize("argv, says", [
    (["node", "--robot", "pioneer3dx", "--dt", "0"], "--dt: expected a positive number of seconds, got 0.0"),
    (["node", "--robot", "pioneer3dx", "--log", "/nonexistent/dir/states.jsonl"], "--log /nonexistent/dir/"),
    (["node", "--robot", "pioneer3dx", "--params", "{b: [1}"], "--params: expected a YAML mapping"),
    (["node", "--robot", "no-such-robot"], "no-such-robot"),
    (["sim-node", "no-such-world", "--robot", "pioneer3dx"], "no-such-world"),
    (["sim-node", "M1", "--robot", "pioneer3dx", "--result", "/nonexistent/dir/r.json"],
     "--result /nonexistent/dir/r.json: its directory does not exist"),
    (["sim-node", "M1", "--robot", "pioneer3dx", "--rate", "-1"], "--rate: expected a number >= 0"),
])
def test_bad_options_are_one_line(argv, says, capsys, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "0")
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and says in err, err


def test_a_bad_domain_id_is_one_line(capsys, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "300")
    assert main(["node", "--robot", "pioneer3dx"]) == 2
    assert "ROS_DOMAIN_ID: expected an integer 0..232, got '300'" in capsys.readouterr().err


# -- two processes on a random domain ---------------------------------------------------------

@dataclass
class RosVector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    """geometry_msgs/msg/Vector3 written out here as ROS 2 names it on DDS (not arbiter's)."""

    x: float64
    y: float64
    z: float64


@dataclass
class RosTwist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    """geometry_msgs/msg/Twist, likewise: what any DDS program that follows ROS 2 would write."""

    linear: RosVector3
    angular: RosVector3


def in_order(received: list, sent: list) -> int:
    """How many of ``received`` match ``sent`` in order, skipping what a slow reader missed."""
    k = matched = 0
    for item in received:
        while k < len(sent) and sent[k] != item:
            k += 1
        if k == len(sent):
            break
        matched, k = matched + 1, k + 1
    return matched


def scripted_decisions(time_limit: float) -> tuple:
    """The in-process closed loop on the same readings: M1 behind a driver that hands the
    sensor models what the simulator node publishes (float32 ranges, no bumper, no door counter)."""
    robot = ScriptedRobot(time_limit=time_limit)
    res = Episode(robot, "idiotypic", load_builtin_paratope("D2"), 0, robot="pioneer3dx",
                  components={"laser": {"noise": 0.0}}).run()
    return res, robot


@pytest.mark.slow
def test_pioneer_finishes_m1_through_dds_deciding_as_the_closed_loop(ros_env, procs, tmp_path):
    graph = Graph()                                      # the participant; the type is the test's own
    dp = graph.participant
    reader = DataReader(dp, Topic(dp, "rt/cmd_vel", RosTwist),
                        qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepAll))
    log, result = tmp_path / "states.jsonl", tmp_path / "sim.json"
    node = procs.start("node", "--robot", "pioneer3dx", "--arbiter", "idiotypic", "--paratope", "D2",
                       "--use-sim-time", "--log", str(log), "--wait", "60")
    sim = procs.start("sim-node", "M1", "--robot", "pioneer3dx", "--lockstep", "--no-noise",
                      "--time-limit", "300", "--result", str(result))
    received = []
    deadline = time.monotonic() + 240
    while sim.poll() is None and time.monotonic() < deadline:
        received += reader.take(N=1000)
        time.sleep(0.02)
    rc, out, err = procs.finish(sim, 10)
    assert rc == 0, err
    node.send_signal(signal.SIGTERM)
    rc, _, node_err = procs.finish(node, 20)
    assert rc == 0 and node_err.strip().splitlines()[-1].startswith("arbiter node: stopped by SIGTERM after"), node_err
    time.sleep(0.5)
    received += reader.take(N=1000)

    expected, robot = scripted_decisions(300.0)
    outcome = json.loads(result.read_text())
    assert outcome["completed"] and expected.completed
    assert outcome["T"] == pytest.approx(expected.T) and outcome["doors_crossed"] == 5
    assert outcome["pose"] == pytest.approx(list(robot.sim.pose), abs=1e-9)
    states = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(states) == expected.iterations - 1      # the last iteration ends with the world
    antigens = get_registry().get("detector", "pioneer-antigens").antigens
    for record, state in zip(expected.trace, states):
        assert state["presenting"] == [antigens[i] for i in record.presenting]
        assert (state["alpha_index"], state["chosen_index"]) == (record.alpha, record.chosen)
        assert state["tau"] == record.tau and state["time"] == pytest.approx(record.time)
        assert state["S1"] == pytest.approx(record.S1, abs=0, rel=1e-12)
        assert state["concentrations"] == pytest.approx(record.concentrations, abs=0, rel=1e-12)

    commands = [(s.linear.x, s.angular.z) for s in received if hasattr(s, "linear")]
    assert commands[-1] == (0.0, 0.0)                  # a stopped node leaves the robot still
    expected_commands = [(v, w) for _, v, w in robot.commands]
    moving = commands[:-1]                             # the closed loop's, and the next step's, sent
    assert len(expected_commands) <= len(moving) + 0.05 * len(expected_commands)   # before the world ended
    assert in_order(moving, expected_commands) >= len(moving) - 1
    graph.close()


def test_no_robot_on_the_domain_is_one_line(ros_env, procs):
    node = procs.start("node", "--robot", "pioneer3dx", "--wait", "1.5")
    rc, out, err = procs.finish(node, 60)
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert err.startswith(f"arbiter node: error: no robot on ROS domain {ros_env} after 1.5 s: nothing on /scan")


def test_a_scan_of_the_wrong_type_is_one_line(ros_env, procs):
    graph = Graph()
    wrong = graph.publisher("/scan", "std_msgs/msg/String", SENSOR_DATA)
    node = procs.start("node", "--robot", "pioneer3dx", "--wait", "30")
    deadline = time.monotonic() + 60
    while node.poll() is None and time.monotonic() < deadline:
        wrong.publish({"data": "not a scan"})
        time.sleep(0.05)
    rc, out, err = procs.finish(node, 10)
    graph.close()
    assert rc == 2 and len(err.strip().splitlines()) == 1
    assert "/scan is published as std_msgs/msg/String; the scan input expects sensor_msgs/msg/LaserScan" in err


@pytest.mark.parametrize("sig, clock", [(signal.SIGINT, "--use-sim-time"), (signal.SIGTERM, None)],
                         ids=["SIGINT-simulated-time", "SIGTERM-wall-time"])
def test_both_nodes_exit_cleanly_on_sigint_and_sigterm(ros_env, procs, sig, clock):
    node = procs.start("node", "--robot", "pioneer3dx", "--wait", "60", *([clock] if clock else []))
    sim = procs.start("sim-node", "M1", "--robot", "pioneer3dx", "--rate", "1")
    graph = Graph()                                    # what the sim-node publishes, as a ROS 2 tool sees it
    topics = {"/scan": SENSOR_DATA, "/odom": SENSOR_DATA, "/tf": DEFAULT, "/tf_static": STATIC, "/clock": CLOCK,
              "/arbiter/state": DEFAULT}
    subs = {t: graph.subscription(t, CLOCK_TYPE if t == "/clock" else m.TYPES[t], q) for t, q in topics.items()}
    seen: dict[str, list] = {t: [] for t in topics}
    end = time.monotonic() + 120                       # both up (imports, kernels), then 2 s more
    while time.monotonic() < end:
        graph.wait(0.05)
        for t, sub in subs.items():
            seen[t] += sub.take()
        if seen["/arbiter/state"] and end - time.monotonic() > 2:
            end = time.monotonic() + 2
    for proc in (sim, node):
        assert proc.poll() is None
        proc.send_signal(sig)
    rc, out, err = procs.finish(sim, 20)
    assert rc == 0 and f"stopped by {signal.Signals(sig).name}" in out and not err.strip()
    rc, out, err = procs.finish(node, 20)
    assert rc == 0 and len(err.strip().splitlines()) == 1
    assert err.startswith(f"arbiter node: stopped by {signal.Signals(sig).name}")
    graph.close()

    assert all(seen.values()), {t: len(v) for t, v in seen.items()}
    assert seen["/scan"][-1].header.frame_id == "laser" and len(seen["/scan"][-1].ranges) == 181
    assert {t.child_frame_id for t in seen["/tf_static"][0].transforms} == \
        {"laser", "camera", *(f"sonar_{k}" for k in range(8))}
    assert seen["/tf"][-1].transforms[0].header.frame_id == "odom"
    clock = [c.clock.sec + c.clock.nanosec * 1e-9 for c in seen["/clock"]]
    assert clock == sorted(clock) and clock[-1] > 1.0
    state = json.loads(seen["/arbiter/state"][-1].data)
    assert {"iteration", "alpha", "chosen", "tau", "S1", "concentrations"} <= set(state)


def test_a_robot_that_falls_silent_stops_the_node_and_the_robot(ros_env, procs):
    graph = Graph()
    reader = DataReader(graph.participant, Topic(graph.participant, "rt/cmd_vel", RosTwist),
                        qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10)))
    node = procs.start("node", "--robot", "pioneer3dx", "--wait", "60", "--stale", "1")
    sim = procs.start("sim-node", "M1", "--robot", "pioneer3dx", "--rate", "1")
    received = []
    end = time.monotonic() + 120                       # until the node drives the robot
    while time.monotonic() < end and len(received) < 10:
        received += reader.take(N=100)
        time.sleep(0.02)
    sim.kill()                                         # the robot's driver dies without a word
    rc, _, err = procs.finish(node, 30)
    received += reader.take(N=100)
    graph.close()
    assert rc == 1 and len(err.strip().splitlines()) == 1
    assert "no message for 1." in err and "of wall time (limit 1 s, --stale)" in err
    twists = [(s.linear.x, s.angular.z) for s in received if hasattr(s, "linear")]
    assert len(twists) > 5 and twists[-1] == (0.0, 0.0)
