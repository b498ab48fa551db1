"""Export and drive meet: ``arbiter drive`` on what ``arbiter export`` wrote of a run presents
the run's dominant antigen in at least 95 % of its iterations, for either robot; the export
carries the camera's sightings (/markers, in the camera frame placed by TF), +inf for no
return, the end state and every door closing."""
from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("mcap_ros2")
pytest.importorskip("rosbags")

from arbiter_core.cli import main  # noqa: E402
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import RUNS_FILE, load_experiment, read_runs, run_experiment  # noqa: E402

from test_ros2 import decode  # noqa: E402

RUN = """\
name: meet-{robot}
seed: 5
robot: {robot}
time_limit: {limit}
systems:
  I_D: {{arbiter: idiotypic, params: {{b: 80, k1: 0.65, k2: 0.05}}}}
stages:
  - {{name: s, world: {world}, systems: [I_D], runs: {{D1: 1}}}}
report: {{trajectories: 0, plots: false}}
"""
CASES = {"pioneer3dx": ("M1", 90), "turtlebot3": ("M1-small", 300)}


@pytest.fixture(scope="module", params=sorted(CASES))
def exported(request, tmp_path_factory):
    robot = request.param
    world, limit = CASES[robot]
    tmp = tmp_path_factory.mktemp(robot)
    (tmp / "run.yaml").write_text(RUN.format(robot=robot, world=world, limit=limit))
    out = tmp / "out"
    run_experiment(load_experiment(tmp / "run.yaml"), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda s: None)
    rec = read_runs(out / RUNS_FILE)[0]
    with np.load(out / rec["trace"]) as z:
        trace = {k: z[k] for k in z.files}
    mcap = tmp / "run.mcap"
    assert main(["export", str(out), "I_D", "-o", str(mcap)]) == 0
    return robot, rec, trace, mcap, tmp


def test_drive_on_an_export_agrees_with_the_run_on_the_dominant_antigen(exported, capsys):
    robot, rec, trace, mcap, tmp = exported
    decisions = tmp / "decisions.mcap"
    assert main(["drive", str(mcap), "--robot", robot, "-o", str(decisions),
                 "--params", "{b: 80, k1: 0.65, k2: 0.05}"]) == 0
    states = [json.loads(s.data) for _, s in decode(decisions)["/arbiter/state"]]
    n = rec["iterations"]
    assert len(states) == n == len(trace["dominant"])
    agree = np.mean([s["dominant_index"] == int(d) for s, d in zip(states, trace["dominant"])])
    assert agree >= 0.95, f"{robot}: the drive presents the run's dominant antigen in {agree:.1%} of iterations"
    if robot == "pioneer3dx":
        assert "door marker seen" in {s["dominant"] for s in states}     # the markers came through


def test_the_export_carries_sightings_no_returns_and_the_end_state(exported):
    robot, rec, trace, mcap, _ = exported
    got = decode(mcap)
    n = rec["iterations"]
    assert len(got["/odom"]) == n + 1 and len(got["/arbiter/state"]) == n
    scans = [s for _, s in got["/scan"]]
    assert any(np.isposinf(s.ranges).any() for s in scans) and all(np.isfinite(s.ranges).sum() for s in scans)
    frame = {"pioneer3dx": "laser", "turtlebot3": "base_scan"}[robot]
    assert {s.header.frame_id for s in scans} == {frame}
    assert {tf.child_frame_id for tf in got["/tf_static"][0][1].transforms} >= {frame, "camera"}
    seen = [mk for _, arr in got["/markers"] for mk in arr.markers]
    assert seen and {mk.header.frame_id for mk in seen} == {"camera"}
    closed = int(rec["doors_crossed"])
    assert len(got["/maze"]) == 1 + closed                          # every door closing, the last one too
    if closed:
        last = got["/maze"][-1][1].markers
        doors = [mk for mk in last if mk.ns == "doors"]
        assert sum(mk.color.r > 0.5 for mk in doors) == closed


def test_a_completed_run_exports_its_last_door_closing_and_its_end_state(tmp_path):
    from pathlib import Path
    world = Path(__file__).resolve().parent / "fixtures" / "worlds" / "one_door.yaml"
    (tmp_path / "run.yaml").write_text(
        "name: done\nseed: 2\nrobot: pioneer3dx\ntime_limit: 120\n"
        "systems: {HAND: {arbiter: table}}\n"
        f"stages: [{{name: s, world: {world}, systems: [HAND], runs: {{D1: 1}}}}]\n"
        "report: {trajectories: 0, plots: false}\n")
    out = tmp_path / "out"
    run_experiment(load_experiment(tmp_path / "run.yaml"), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda s: None)
    rec = read_runs(out / RUNS_FILE)[0]
    assert rec["completed"] and rec["doors_crossed"] == 1
    mcap = tmp_path / "done.mcap"
    assert main(["export", str(out), "HAND", "-o", str(mcap)]) == 0
    got = decode(mcap)
    t_end = int(round(rec["T"] * 1e9))
    assert got["/odom"][-1][0] == t_end and len(got["/odom"]) == rec["iterations"] + 1
    (t0, first), (t1, last) = got["/maze"][0], got["/maze"][-1]
    assert len(got["/maze"]) == 2 and t0 == 0 and t1 == t_end      # the last door closes at the end state
    door = lambda arr: next(mk for mk in arr.markers if mk.ns == "doors")  # noqa: E731
    assert door(first).color.g > 0.5 and door(last).color.r > 0.5  # open, then closed
