"""arbiter drive refuses what the bag fuzzer (tests/fuzz_bags.py) found it mishandling: one
line and exit 2, nothing written, no warning before the error; and numbers it must not
take silently (a pose or a laser mount that is not finite, a corrupted MCAP chunk)."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

pytest.importorskip("mcap_ros2")
pytest.importorskip("rosbags")

from arbiter_core.cli import main  # noqa: E402

from ros2_robot import write_rosbag2  # noqa: E402
from tb3_bag import tb3_log  # noqa: E402

BURGER = "turtlebot3"


@pytest.fixture(scope="module")
def log():
    return tb3_log(3.0)


@pytest.fixture(scope="module")
def bag(log, tmp_path_factory):
    path = tmp_path_factory.mktemp("tb3") / "bag"
    write_rosbag2(path, log, storage="mcap")
    return path


def drive(capsys, *args):
    try:
        code = main(["drive", *map(str, args)])
    except SystemExit as exc:                                # argparse's refusals
        code = exc.code
    cap = capsys.readouterr()
    return code, cap.err.strip().splitlines()


def refused(capsys, *args) -> str:
    code, err = drive(capsys, *args)
    assert code == 2 and len(err) == 1, err
    return err[0]


def test_an_output_that_is_a_directory_is_refused_before_the_drive(bag, tmp_path, capsys):
    line = refused(capsys, bag, "--robot", BURGER, "-o", tmp_path)
    assert line == f"arbiter drive: error: {tmp_path}: is a directory; expected the path of the .mcap file to write"
    assert list(tmp_path.iterdir()) == []


def test_an_output_in_a_missing_directory_is_one_line_without_the_drives_notes(bag, tmp_path, capsys):
    out = tmp_path / "nowhere" / "d.mcap"
    line = refused(capsys, bag, "--robot", BURGER, "-o", out)
    assert line == f"arbiter drive: error: {out}: the output's directory does not exist"


def test_the_notes_follow_the_written_file(bag, tmp_path, capsys):
    code, err = drive(capsys, bag, "--robot", BURGER, "-o", tmp_path / "d.mcap")
    assert code == 0 and (tmp_path / "d.mcap").is_file()
    assert err and all(line.startswith("arbiter drive: note: ") for line in err)


@pytest.mark.parametrize("option", ["--start=nan", "--end=inf", "--start=-inf", "--laser-pose=nan,0,0",
                                    "--laser-pose=0,inf,0"])
def test_a_window_or_a_laser_pose_that_is_not_finite_is_refused(bag, tmp_path, capsys, option):
    line = refused(capsys, bag, "--robot", BURGER, "-o", tmp_path / "d.mcap", option)
    name = option.split("=")[0]
    assert line.startswith(f"arbiter drive: error: argument {name}: expected ")
    assert not (tmp_path / "d.mcap").exists()


def test_skip_gaps_with_every_window_left_out_is_one_line_and_warns_of_nothing(log, tmp_path, capsys):
    sparse = [(t * 10 if topic == "/scan" else t, topic, ty, msg) for t, topic, ty, msg in log]
    write_rosbag2(tmp_path / "bag", sorted(sparse, key=lambda e: e[0]), storage="mcap")
    line = refused(capsys, tmp_path / "bag", "--robot", BURGER, "--skip-gaps", "-o", tmp_path / "d.mcap")
    assert "no window of the bag is left to drive" in line and "/scan has none from" in line
    assert not (tmp_path / "d.mcap").exists()


def test_skip_gaps_with_a_window_before_the_bag_is_one_line_and_warns_of_nothing(bag, tmp_path, capsys):
    line = refused(capsys, bag, "--robot", BURGER, "--skip-gaps", "--start=-10", "--end=-5", "-o", tmp_path / "d.mcap")
    assert "the bag window is empty" in line


def with_value(log, topic, path, value, every=False):
    out = copy.deepcopy(log)
    hits = [msg for _, tp, _, msg in out if tp == topic]
    for msg in hits if every else hits[3:4]:
        for key in path[:-1]:
            msg = msg[key]
        msg[path[-1]] = value
    return out


@pytest.mark.parametrize("field,value", [("x", math.nan), ("y", math.inf)])
def test_an_odometry_pose_that_is_not_finite_is_refused_naming_topic_and_time(log, tmp_path, capsys, field, value):
    write_rosbag2(tmp_path / "bag", with_value(log, "/odom", ("pose", "pose", "position", field), value), "mcap")
    line = refused(capsys, tmp_path / "bag", "--robot", BURGER, "-o", tmp_path / "d.mcap")
    assert line.startswith(f"arbiter drive: error: {tmp_path / 'bag'}: /odom at t=0.100 s: the pose (x, y, yaw) = (")
    assert line.endswith("is not finite")


def test_a_laser_mount_that_is_not_finite_is_refused_naming_the_frame(log, tmp_path, capsys):
    bad = with_value(log, "/tf_static", ("transforms", 1, "transform", "translation", "x"), math.nan, every=True)
    write_rosbag2(tmp_path / "bag", bad, "mcap")
    line = refused(capsys, tmp_path / "bag", "--robot", BURGER, "-o", tmp_path / "d.mcap")
    assert "the transform of frame 'base_scan' to 'base_link' in /tf_static or /tf is not finite" in line
    code, err = drive(capsys, tmp_path / "bag", "--robot", BURGER, "--laser-pose=-0.032,0,0", "-o", tmp_path / "d.mcap")
    assert code == 0, err


def chunked_mcap(path, log):
    """``log`` as an MCAP file of uncompressed chunks with their CRCs (as mcap's writer makes them)."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer
    from rosbags.typesys import Stores, get_typestore

    store, schemas = get_typestore(Stores.ROS2_HUMBLE), {}
    with open(path, "wb") as fh:
        writer = Writer(fh, compression=CompressionType.NONE)
        for t, topic, ty, msg in log:
            if ty not in schemas:
                schemas[ty] = writer.register_msgdef(ty, store.generate_msgdef(ty, ros_version=2)[0])
            writer.write_message(topic, schemas[ty], msg, log_time=t, publish_time=t)
        writer.finish()


def test_an_mcap_file_whose_chunk_was_changed_is_refused_not_read(log, tmp_path, capsys):
    from mcap.reader import make_reader

    good, corrupt = tmp_path / "good.mcap", tmp_path / "corrupt.mcap"
    chunked_mcap(good, log)
    code, err = drive(capsys, good, "--robot", BURGER, "-o", tmp_path / "d.mcap")
    assert code == 0, err
    raw = bytearray(good.read_bytes())
    at = raw.index(np.float32(0.17).tobytes())                 # a range of the object's beams, in a chunk
    raw[at:at + 4] = np.float32(0.5).tobytes()
    corrupt.write_bytes(bytes(raw))
    with open(corrupt, "rb") as fh:                            # unchecked, the change reads as data
        assert sum(1 for _ in make_reader(fh).iter_messages()) == len(log)
    line = refused(capsys, corrupt, "--robot", BURGER, "-o", tmp_path / "e.mcap")
    assert line.startswith(f"arbiter drive: error: {corrupt}: cannot read it as an MCAP file of ROS 2 messages: ")
    assert "crc" in line.lower() and not (tmp_path / "e.mcap").exists()
