"""The live nodes against other DDS implementations, in small programs that follow ROS 2's
conventions (``rt/cmd_vel``, ``geometry_msgs::msg::dds_::Twist_``, the default QoS) on
loopback: Fast DDS (C++, the middleware of ROS 2's default RMW, rmw_fastrtps_cpp) and Cyclone
DDS 0.10 in C (the version under Humble's rmw_cyclonedds_cpp). Each runs where the machine
has that library and its IDL compiler (Debian: ``apt-get install libfastrtps-dev fastddsgen``,
``apt-get install cyclonedds-dev cyclonedds-tools``), and skips elsewhere."""
from __future__ import annotations

import json
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

pytest.importorskip("cyclonedds.domain", reason="the live ROS 2 nodes need cyclonedds (extra ros2-live)")

from arbiter_ros2.live.graph import LOOPBACK_CONFIG  # noqa: E402

from live_nodes import procs, ros_env  # noqa: E402,F401 - a random domain, no process left behind

SOURCES = Path(__file__).parent / "interop"
HAVE_FASTDDS = bool(shutil.which("fastddsgen") and shutil.which("g++") and Path("/usr/include/fastdds").is_dir())
HAVE_CYCLONE_C = bool(shutil.which("idlc") and shutil.which("gcc") and Path("/usr/include/dds/dds.h").is_file())


def built(factory, available: bool, install: str, source: str, generate: list[str], compile_: list[str]) -> Path:
    """``source`` (of tests/interop) compiled with its types generated from Twist.idl; the test is
    skipped, naming ``install``, where the library is not there."""
    if not available:
        pytest.skip(f"not installed here ({install})")
    tmp = factory.mktemp(Path(source).stem)
    for name in ("Twist.idl", source):
        shutil.copy(SOURCES / name, tmp / name)
    subprocess.run(generate, cwd=tmp, check=True, capture_output=True, timeout=120)
    subprocess.run(compile_, cwd=tmp, check=True, capture_output=True, timeout=300)
    return tmp / "program"


@pytest.fixture(scope="module")
def fastdds_twist(tmp_path_factory) -> Path:
    """The Fast DDS program (sub or pub)."""
    return built(tmp_path_factory, HAVE_FASTDDS, "apt-get install libfastrtps-dev fastddsgen", "fastdds_twist.cpp",
                 ["fastddsgen", "-replace", "Twist.idl"],
                 ["g++", "-O0", "-std=c++17", "-o", "program", "fastdds_twist.cpp", "Twist.cxx",
                  "TwistPubSubTypes.cxx", "-lfastrtps", "-lfastcdr"])


@pytest.fixture(scope="module")
def cyclone_c_twist_sub(tmp_path_factory) -> Path:
    """The Cyclone DDS C subscriber."""
    return built(tmp_path_factory, HAVE_CYCLONE_C, "apt-get install cyclonedds-dev cyclonedds-tools",
                 "cyclonedds_twist_sub.c", ["idlc", "Twist.idl"],
                 ["gcc", "-O0", "-o", "program", "cyclonedds_twist_sub.c", "Twist.c", "-lddsc"])


def commands_received(procs, sub_argv: list[str]) -> tuple[int, list[tuple[float, float]]]:
    """Run node and sim-node (lockstep, 3 s) beside a subscriber; the node's command count and
    the (v, omega) the subscriber printed."""
    sub = procs.start_program(*sub_argv)
    node = procs.start("node", "--robot", "pioneer3dx", "--paratope", "D2", "--use-sim-time", "--wait", "60")
    sim = procs.start("sim-node", "M1", "--robot", "pioneer3dx", "--lockstep", "--no-noise", "--time-limit", "3")
    rc, _, err = procs.finish(sim, 60)
    assert rc == 0, err
    node.send_signal(signal.SIGTERM)
    rc, _, err = procs.finish(node, 20)
    assert rc == 0, err
    sent = int(err.split(" iterations, ")[1].split(" commands")[0]) + 1      # and the zero at the end
    sub.send_signal(signal.SIGTERM)
    _, out, _ = procs.finish(sub, 20)
    return sent, [tuple(map(float, line.split()[1:])) for line in out.splitlines() if line.startswith("twist ")]


@pytest.mark.slow
def test_a_fast_dds_subscriber_receives_the_nodes_commands(fastdds_twist, ros_env, procs):
    sent, twists = commands_received(procs, [str(fastdds_twist), "sub", str(ros_env), "120"])
    assert len(twists) == sent and twists[-1] == (0.0, 0.0)


@pytest.mark.slow
def test_a_fast_dds_publisher_drives_the_sim_node(fastdds_twist, ros_env, procs, tmp_path):
    pub = procs.start_program(str(fastdds_twist), "pub", str(ros_env), "120")
    result = tmp_path / "sim.json"
    sim = procs.start("sim-node", "M1", "--robot", "pioneer3dx", "--lockstep", "--time-limit", "2",
                      "--result", str(result))                     # 20 steps, one per Twist received
    rc, _, err = procs.finish(sim, 120)
    pub.send_signal(signal.SIGTERM)
    procs.finish(pub, 20)
    outcome = json.loads(result.read_text())
    assert rc == 0 and outcome["commands"] == outcome["steps"] == 20
    assert outcome["pose"][:2] != pytest.approx([1.5, 1.5])


@pytest.mark.slow
def test_a_cyclone_dds_0_10_c_subscriber_receives_the_nodes_commands(cyclone_c_twist_sub, ros_env, procs,
                                                                       monkeypatch):
    monkeypatch.setenv("CYCLONEDDS_URI", LOOPBACK_CONFIG)   # for all three: the nodes read it as Cyclone does
    sent, twists = commands_received(procs, [str(cyclone_c_twist_sub), str(ros_env), "120"])
    assert len(twists) == sent and twists[-1] == (0.0, 0.0)
