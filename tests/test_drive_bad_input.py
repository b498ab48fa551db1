"""arbiter drive refuses what the bag fuzzer (tests/fuzz_bags.py) found it mishandling: one
line and exit 2, nothing written, no warning before the error; and numbers it must not
take silently (a pose or a laser mount that is not finite, a corrupted MCAP chunk)."""
from __future__ import annotations

import copy
import math
import shutil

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


@pytest.mark.parametrize("q, norm2", [({"x": 0.0, "y": 0.0, "z": 0.0, "w": 0.0}, "0"),
                                      ({"x": 0.0, "y": 0.0, "z": 0.6, "w": 1.6}, "2.92"),
                                      ({"x": 0.0, "y": 0.0, "z": math.nan, "w": 1.0}, "nan")])
def test_an_odometry_orientation_that_is_not_a_unit_quaternion_is_refused(log, tmp_path, capsys, q, norm2):
    """The yaw of a quaternion that is not a unit one is not the heading it records (a zero
    one, from an odometry node that never set it, read as heading 0)."""
    write_rosbag2(tmp_path / "bag", with_value(log, "/odom", ("pose", "pose", "orientation"), q), "mcap")
    line = refused(capsys, tmp_path / "bag", "--robot", BURGER, "-o", tmp_path / "d.mcap")
    assert line.startswith(f"arbiter drive: error: {tmp_path / 'bag'}: /odom at t=0.100 s: pose.pose.orientation "
                           "(x, y, z, w) = (")
    assert line.endswith(f"is not a unit quaternion (x² + y² + z² + w² = {norm2}); expected 1 within 0.01, "
                         "as tf2 requires")
    assert not (tmp_path / "d.mcap").exists()


def test_an_orientation_within_tf2s_tolerance_of_unit_is_read(log, tmp_path, capsys):
    scaled = copy.deepcopy(log)
    for _, topic, _, msg in scaled:
        if topic == "/odom":
            q = msg["pose"]["pose"]["orientation"]
            q.update({k: v * 1.004 for k, v in q.items()})          # |q|^2 = 1.008: float32 drift
    write_rosbag2(tmp_path / "bag", scaled, "mcap")
    code, err = drive(capsys, tmp_path / "bag", "--robot", BURGER, "-o", tmp_path / "d.mcap")
    assert code == 0, err


@pytest.fixture(scope="module")
def pioneer_log():
    from fuzz_bags import seed_logs
    return seed_logs()["pioneer"]


def with_cube(log, x, y, width, height):
    """``log`` with one marker in view in its fourth MarkerArray message."""
    from arbiter_ros2 import messages as m

    out = copy.deepcopy(log)
    t, _, _, msg = [e for e in out if e[1] == "/markers"][3]
    msg["markers"] = [m.sighting_marker(t, 0, x, y, width, height)]
    return out


@pytest.mark.parametrize("cube", [(math.nan, 0.2, 0.3, 0.3), (1.0, math.inf, 0.3, 0.3), (1.0, 0.2, math.nan, 0.3),
                                  (1.0, 0.2, 0.3, -math.inf)])
def test_a_marker_cube_whose_position_or_size_is_not_a_finite_one_is_refused(pioneer_log, tmp_path, capsys, cube):
    write_rosbag2(tmp_path / "ok", with_cube(pioneer_log, 1.0, 0.2, 0.3, 0.3), "mcap")
    code, err = drive(capsys, tmp_path / "ok", "--robot", "pioneer3dx", "-o", tmp_path / "d.mcap")
    assert code == 0, err
    write_rosbag2(tmp_path / "bag", with_cube(pioneer_log, *cube), "mcap")
    line = refused(capsys, tmp_path / "bag", "--robot", "pioneer3dx", "-o", tmp_path / "e.mcap")
    assert line.startswith(f"arbiter drive: error: {tmp_path / 'bag'}: /markers at t=0.300 s: marker id 0: position "
                           "(x, y) = (")
    assert line.endswith("; expected a finite position and size")
    assert not (tmp_path / "e.mcap").exists()


def test_a_rosbag2_sqlite_storage_that_fails_its_integrity_check_is_refused(log, tmp_path, capsys):
    """SQLite keeps no checksums: what its integrity check finds (here page 1's header
    counting 60 fragmented bytes it does not have) is refused; a number changed inside a
    message's data is not found, and reads as recorded (docs/ros2.md says so)."""
    write_rosbag2(tmp_path / "good", log, storage="sqlite3")
    (db,) = (tmp_path / "good").glob("*.db3")
    raw = bytearray(db.read_bytes())
    assert raw[100] == 0x0D and raw[107] == 0                  # page 1: a table leaf, no fragmented bytes
    damaged = tmp_path / "damaged"
    shutil.copytree(tmp_path / "good", damaged)
    (damaged / db.name).write_bytes(bytes(raw[:107] + bytes([60]) + raw[108:]))
    line = refused(capsys, damaged, "--robot", BURGER, "-o", tmp_path / "d.mcap")
    assert line == (f"arbiter drive: error: {damaged}: {db.name}: the SQLite storage is damaged (Fragmentation of "
                    "0 bytes reported as 60 on page 1); expected a database that passes SQLite's integrity check")
    assert not (tmp_path / "d.mcap").exists()
    changed = tmp_path / "changed"
    shutil.copytree(tmp_path / "good", changed)
    at = raw.index(np.float32(0.17).tobytes())                 # a range of the object's beams
    (changed / db.name).write_bytes(bytes(raw[:at] + np.float32(0.5).tobytes() + raw[at + 4:]))
    code, err = drive(capsys, changed, "--robot", BURGER, "-o", tmp_path / "d.mcap")
    assert code == 0, err


def test_a_signalling_nan_in_a_scan_is_no_measurement_and_no_warning(log, tmp_path, capsys):
    """A damaged range whose bits are a signalling NaN made numpy warn while it was read:
    a line before the refusal, or among the notes of a drive that succeeds."""
    write_rosbag2(tmp_path / "good", log, storage="mcap")
    (data,) = (tmp_path / "good").glob("*.mcap")
    raw = bytearray(data.read_bytes())
    at = raw.index(np.float32(0.17).tobytes())                 # a range of the object's beams
    shutil.copytree(tmp_path / "good", tmp_path / "bag")
    (tmp_path / "bag" / data.name).write_bytes(bytes(raw[:at] + b"\x01\x00\xa0\x7f" + raw[at + 4:]))
    code, err = drive(capsys, tmp_path / "bag", "--robot", BURGER, "-o", tmp_path / "d.mcap")
    assert code == 0 and err and all(line.startswith("arbiter drive: note: ") for line in err), err
    line = refused(capsys, tmp_path / "bag", "--robot", BURGER, "--start=10", "-o", tmp_path / "e.mcap")
    assert "the bag window is empty (start 10.000 s, end 3.000 s)" in line and not (tmp_path / "e.mcap").exists()
