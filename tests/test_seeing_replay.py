"""``arbiter replay``: run lookup; door states, rays and markers from the simulator's own
state (the trace's doors, the opened world's scanner and camera); the end state as the last
frame; and the GIF of a real run (frame count and durations from speed and fps, frames
that differ)."""
from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from PIL import Image

from arbiter_core.cli import app as cli
from arbiter_core.errors import ArbiterInputError
from arbiter_core.registry import get_registry
from arbiter_core.views import scene as scene_module
from arbiter_core.views.replay import Renderer, caption, frame_iterations, frame_states, write_replay
from arbiter_core.views.scene import find_run, load_run, markers_in_view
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


# -- the simulator's own state ------------------------------------------------------------------

def test_the_trace_records_the_doors_closed_at_each_iteration_and_the_end_state(run_dir):
    crossed = []
    for rec in records(run_dir):
        scene = load_run(run_dir, rec["run_id"])
        tr = scene.trace
        assert tr["doors_closed"].shape == (scene.n, len(scene.world_map.doors))
        assert not tr["doors_closed"][0].any()  # all open at the start
        # a door once closed stays closed, and the end state holds every door the run crossed
        assert np.all(np.diff(tr["doors_closed"].astype(int), axis=0) >= 0)
        assert int(tr["end_doors_closed"].sum()) == rec["doors_crossed"]
        assert float(tr["end_time"]) == pytest.approx(rec["T"])
        assert int(scene.doors_at(scene.states - 1).sum()) == rec["doors_crossed"]
        assert int((scene.door_closed_at < scene.states).sum()) == rec["doors_crossed"]
        crossed.append(rec["doors_crossed"])
    assert max(crossed) >= 2  # the checks above saw doors close


def test_rays_and_markers_are_the_worlds_own_at_the_traced_pose(run_dir):
    scene = load_run(run_dir, "I_D/D1/0")
    reg = get_registry()
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 19)
    for i in (0, scene.n // 2, scene.states - 1):
        fresh = reg.open_world("M1")  # a world of its own, placed by hand at the same state
        fresh.place(scene.pose_at(i), scene.doors_at(i).tolist())
        want = fresh.range_scan(bearings, scene.laser.max_range, offset=scene.laser.offset)
        np.testing.assert_array_equal(scene.laser_ranges(i, bearings), want)
        seen = [m.marker for m in fresh.visible_markers(math.radians(scene.camera.fov), scene.camera.max_range,
                                                        offset=scene.camera.offset)]
        assert markers_in_view(scene, i) == seen
    assert not hasattr(scene_module, "cast_rays") and not hasattr(scene_module, "door_close_iterations")


def test_the_replays_last_frame_is_the_end_state(run_dir):
    rec = max(records(run_dir), key=lambda r: (r["doors_crossed"], r["run_id"]))
    scene = load_run(run_dir, rec["run_id"])
    states = frame_states(scene, 40.0, 10.0)
    assert states[-1] == scene.n and scene.pose_at(states[-1]) == tuple(float(v) for v in scene.trace["end_pose"])
    last = caption(scene, int(states[-1]), int(scene.doors_at(scene.n).sum()))
    n_doors = len(scene.world_map.doors)
    assert f"t = {rec['T']:6.1f} s   doors {rec['doors_crossed']}/{n_doors}" in last and "end of run" in last


def test_no_tau_before_the_first_scored_iteration(run_dir):
    scene = load_run(run_dir, "R1/D1/1")
    assert "last tau = none yet" in caption(scene, 0, 0)
    assert f"last tau = {float(scene.trace['tau'][0]):+.2f}" in caption(scene, 1, 0)


def test_the_strip_names_its_antibodies_and_has_a_colour_scale(run_dir):
    scene = load_run(run_dir, "I_D/D1/0")
    fig = Renderer(scene, dpi=40).fig
    strip = next(a for a in fig.axes if a.get_xlabel().startswith("time (s)"))
    labels = [t.get_text() for t in strip.get_yticklabels()]
    assert labels == scene.antibodies and "track-blobs" in labels
    bars = [a for a in fig.axes if a is not strip and a.get_ylabel() == "concentration (normalized)"]
    assert len(bars) == 1
    fig.canvas.draw()
    tight = fig.get_tightbbox(fig.canvas.get_renderer())  # inches: everything drawn, text included
    assert tight.x0 >= -0.01 and tight.y0 >= -0.01
    assert tight.x1 <= fig.get_figwidth() + 0.01 and tight.y1 <= fig.get_figheight() + 0.01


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
    (["-o", "x.gif", "--speed", "0.1"], "frames is too many for a GIF (at most 6000); raise --speed"),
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


def test_the_default_output_goes_beside_the_results(run_dir, tmp_path, capsys, monkeypatch):
    results = tmp_path / "results"
    shutil.copytree(run_dir, results)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    code = cli.main(["replay", str(results), "R1/D1/1", "--speed", "100", "--fps", "1", "--dpi", "40"])
    out = capsys.readouterr().out
    (gif,) = (results / "replays").iterdir()
    assert code == 0 and out.startswith(f"{gif}: ") and "R1_D1_1" in gif.name and gif.suffix == ".gif"
    assert list(work.iterdir()) == []                   # nothing in the working directory
    help_text = " ".join(cli.build_parser()._subparsers._group_actions[0].choices["replay"].format_help().split())
    assert "(default: DIR/replays/RUN_ID.gif" in help_text and "-o PATH, --out PATH, --output PATH" in cli.usage()


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not installed")
def test_mp4_with_ffmpeg(run_dir, tmp_path):
    out = tmp_path / "r.mp4"
    n = write_replay(load_run(run_dir, "R1/D1/1"), out, speed=100.0, fps=4.0, dpi=40)
    assert n == 6 and out.stat().st_size > 1000      # the run finishes M1 at 147.7 s: a frame per 25 s
    assert out.read_bytes()[4:8] == b"ftyp"
