"""``arbiter replay``: run lookup, door states and rays rebuilt from the geometry, and the
GIF of a real run (frame count and durations from speed and fps, frames that differ)."""
from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from matplotlib.path import Path
from PIL import Image

from arbiter_core.cli import app as cli
from arbiter_core.errors import ArbiterInputError
from arbiter_core.protocols import Door, WorldMap
from arbiter_core.registry import get_registry
from arbiter_core.views.replay import frame_iterations, write_replay
from arbiter_core.views.scene import (cast_rays, door_close_iterations, find_run, load_run, sensor_origin,
                                static_segments)
from seeing_run import make_run


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("seeing"))[0]


def records(out):
    return [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]


# -- finding a run ----------------------------------------------------------------------------

IDS = [{"run_id": "m1/M1/I_D/D1/0/11"}, {"run_id": "m1/M1/I_D/D1/1/12"}, {"run_id": "m1/M1/R1/D1/0/13"}]


def test_a_run_is_found_by_id_prefix_or_substring():
    assert find_run(IDS, "m1/M1/I_D/D1/1/12")["run_id"] == "m1/M1/I_D/D1/1/12"
    assert find_run(IDS, "m1/M1/R1")["run_id"] == "m1/M1/R1/D1/0/13"
    assert find_run(IDS, "D1/1/")["run_id"] == "m1/M1/I_D/D1/1/12"


def test_an_ambiguous_run_id_lists_the_matches():
    with pytest.raises(ArbiterInputError, match=r"matches 2 runs \(m1/M1/I_D/D1/0/11, m1/M1/I_D/D1/1/12\)"):
        find_run(IDS, "I_D")


def test_an_unknown_run_id_suggests_the_closest():
    with pytest.raises(ArbiterInputError, match=r"no run id 'm1/M1/R2/D1/0/13'.*closest: m1/M1/R1/D1/0/13"):
        find_run(IDS, "m1/M1/R2/D1/0/13")


# -- geometry ---------------------------------------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(st.floats(0.3, 20.7), st.floats(0.3, 11.7), st.floats(-math.pi, math.pi))
@example(5.5, 1.25, 0.0)  # inside an obstacle
@example(1.5, 1.5, math.pi / 2)  # M1's start
def test_rays_match_the_simulators_range_scan(x, y, theta):
    sim = get_registry().open_world("M1")
    try:
        sim.set_pose(x, y, theta)
    except ArbiterInputError:
        return  # touching an obstacle or a wall
    if any(Path(p).contains_point((x, y)) for p in sim.world_map().obstacles):
        return  # wholly inside an obstacle, whose one-sided outline the simulator's rays leave
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 19)
    want = sim.range_scan(bearings, 8.0, offset=(0.15, 0.0))
    got = cast_rays(static_segments(sim.world_map()), sensor_origin((x, y, theta), (0.15, 0.0)),
                    bearings + theta, 8.0)
    np.testing.assert_allclose(got, want, atol=1e-9)


ONE_DOOR = WorldMap(name="door", bounds=(0.0, 0.0, 4.0, 2.0), walls=np.zeros((0, 2, 2)),
                    doors=[Door(line=np.array([[2.0, 0.0], [2.0, 2.0]]),
                                marker=np.array([[1.9, 0.9], [2.1, 0.9], [2.1, 1.1], [1.9, 1.1]]))],
                    robot_radius=0.25)


def test_a_door_closes_once_the_robot_is_a_radius_past_its_line():
    x = np.array([1.0, 1.5, 1.9, 2.1, 2.2, 2.3, 2.6])
    assert door_close_iterations(x, np.ones_like(x), ONE_DOOR).tolist() == [5]


def test_backing_out_through_a_door_cancels_it():
    x = np.array([1.5, 1.9, 2.1, 1.9, 1.5, 1.0])
    assert door_close_iterations(x, np.ones_like(x), ONE_DOOR).tolist() == [len(x)]


def test_a_last_crossing_after_the_last_pose_closes_at_the_end():
    x = np.array([1.0, 1.5, 1.9])
    assert door_close_iterations(x, np.ones_like(x), ONE_DOOR, crossed=1).tolist() == [2]
    assert door_close_iterations(x, np.ones_like(x), ONE_DOOR, crossed=0).tolist() == [3]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.95), min_size=1, max_size=30), st.lists(st.floats(0.0, 2.0), min_size=30, max_size=30))
def test_a_path_that_never_reaches_a_door_never_closes_it(xs, ys):
    x = np.array(xs)
    assert door_close_iterations(x, np.array(ys[:len(xs)]), ONE_DOOR).tolist() == [len(x)]


def test_door_states_from_real_traces_agree_with_the_runs(run_dir):
    crossed = []
    for rec in records(run_dir):
        scene = load_run(run_dir, rec["run_id"])
        closed = int((scene.door_closed_at < scene.n).sum())
        assert closed == rec["doors_crossed"], rec["run_id"]
        crossed.append(closed)
    assert max(crossed) >= 2  # the check above saw doors close


def test_the_robots_sensors_come_from_its_components(run_dir):
    scene = load_run(run_dir, "R1/D1/1")
    assert (scene.laser.fov, scene.laser.max_range, scene.laser.offset) == (180.0, 8.0, (0.15, 0.0))
    assert (scene.camera.fov, scene.camera.max_range) == (60.0, 8.0)
    assert scene.antibodies[13] == "track-blobs" and len(scene.antigens) == 8


# -- frames -----------------------------------------------------------------------------------

@given(st.floats(1.0, 2000.0), st.floats(0.5, 200.0), st.floats(1.0, 30.0))
def test_frames_follow_simulated_time(T, speed, fps):
    times = np.arange(0.0, T, 0.5)
    idx = frame_iterations(times, T, speed, fps)
    assert len(idx) == math.floor(T * fps / speed + 1e-9) + 1
    assert np.all(np.diff(idx) >= 0)
    at = np.arange(len(idx)) * speed / fps
    assert np.all(times[idx] <= at + 1e-6)
    nxt = np.minimum(idx + 1, len(times) - 1)
    assert np.all((times[nxt] > at) | (idx == len(times) - 1))


def test_the_gif_has_one_frame_per_step_of_simulated_time(run_dir, tmp_path):
    scene = load_run(run_dir, "R1/D1/1")
    out = tmp_path / "r.gif"
    n = write_replay(scene, out, speed=60.0, fps=5.0, dpi=50)
    assert n == math.floor(scene.end_time * 5.0 / 60.0) + 1 == 13
    im = Image.open(out)
    assert im.n_frames == n
    frames, durations = [], []
    for k in range(n):
        im.seek(k)
        durations.append(im.info["duration"])
        frames.append(np.asarray(im.convert("RGB"), dtype=np.int16))
    assert durations == [200] * n
    changed = [np.abs(a - b).sum() > 0 for a, b in zip(frames, frames[1:])]
    assert all(changed)
    assert [p.name for p in tmp_path.iterdir()] == ["r.gif"]  # no temporary file left


def test_cli_replay_writes_a_gif(run_dir, tmp_path, capsys):
    out = tmp_path / "cli.gif"
    code = cli.main(["replay", str(run_dir), "I_D/D1/0", "-o", str(out), "--speed", "100", "--fps", "2",
                     "--dpi", "40"])
    stdout = capsys.readouterr().out
    assert code == 0 and out.is_file()
    assert "4 frames at 2 fps (100x)" in stdout
    assert Image.open(out).n_frames == 4


def test_cli_replay_unknown_run_exits_2_with_suggestions(run_dir, tmp_path, capsys):
    out = tmp_path / "x.gif"
    code = cli.main(["replay", str(run_dir), "m1/M1/R9/D1/0", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "no run id 'm1/M1/R9/D1/0'" in err and "closest: m1/M1/" in err
    assert not out.exists()


@pytest.mark.parametrize("argv, message", [
    (["-o", "x.avi"], "expected an output file ending in .gif or .mp4"),
    (["-o", "missing/x.gif"], "no such directory"),
    (["-o", "x.gif", "--speed", "0.1"], "15001 frames is too many for a GIF (at most 6000); raise --speed"),
])
def test_cli_replay_bad_arguments_exit_2(run_dir, tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code = cli.main(["replay", str(run_dir), "R1/D1/1", *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_cli_replay_refuses_a_speed_of_zero(run_dir, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["replay", str(run_dir), "R1/D1/1", "--speed", "0"])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "--speed: expected a positive number, got 0" in err and err.count("\n") == 1


def test_mp4_without_ffmpeg_is_a_one_line_error(run_dir, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    code = cli.main(["replay", str(run_dir), "R1/D1/1", "-o", str(tmp_path / "r.mp4")])
    err = capsys.readouterr().err
    assert code == 2 and "needs ffmpeg on PATH" in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_an_ffmpeg_failure_exits_1_and_leaves_nothing(run_dir, tmp_path, capsys, monkeypatch):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "ffmpeg"
    fake.write_text("#!/bin/sh\n/bin/cat > /dev/null\necho \"Unknown encoder 'libx264'\" >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", str(bin_dir))
    out = tmp_path / "r.mp4"
    code = cli.main(["replay", str(run_dir), "R1/D1/1", "-o", str(out), "--speed", "100", "--dpi", "40"])
    err = capsys.readouterr().err
    assert code == 1 and "r.mp4: ffmpeg failed: Unknown encoder 'libx264'" in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bin"]


def test_the_default_output_is_run_gif(run_dir, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = cli.main(["replay", str(run_dir), "R1/D1/1", "--speed", "100", "--fps", "1", "--dpi", "40"])
    assert code == 0 and capsys.readouterr().out.startswith("run.gif: ")
    assert [p.name for p in tmp_path.iterdir()] == ["run.gif"]
    help_text = " ".join(cli.build_parser()._subparsers._group_actions[0].choices["replay"].format_help().split())
    assert "(default: run.gif)" in help_text and "-o PATH, --out PATH, --output PATH" in cli.usage()


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not installed")
def test_mp4_with_ffmpeg(run_dir, tmp_path):
    out = tmp_path / "r.mp4"
    n = write_replay(load_run(run_dir, "R1/D1/1"), out, speed=100.0, fps=4.0, dpi=40)
    assert n == 7 and out.stat().st_size > 1000
    assert out.read_bytes()[4:8] == b"ftyp"
