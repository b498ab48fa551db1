"""The world check (arbiter_core.worldcheck): the start free, every door reachable in order by a
disc of the robot's radius with the doors closing behind it, no door in or behind a wall; run by
``validate`` (and so ``run``) and ``render``, on every shipped world and the Stage imports."""
from __future__ import annotations

import math
import re
import shutil
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arbiter_core.cli import app as cli
from arbiter_core.episode import run_episode
from arbiter_core.protocols import Door, WorldMap
from arbiter_core.registry import get_registry, registry_from_plugins, set_registry
from arbiter_core.worldcheck import CELLS_PER_RADIUS, world_problem

ROOT = Path(__file__).resolve().parents[1]
STAGE = ROOT.parent / "shared" / "stage"
STAGE_WORLDS = sorted(STAGE.glob("*.world")) if STAGE.is_dir() else []


def docs_world() -> str:
    """The YAML world of docs/worlds.md's format section, as a user copies it."""
    text = (ROOT / "docs" / "worlds.md").read_text(encoding="utf-8")
    section = text[text.index("## The YAML format"):]
    return section[section.index("```yaml\n") + 8:section.index("\n```", section.index("```yaml\n"))] + "\n"


#: The docs' example as it was: its second door in the boundary wall (x = 8, bounds [0, 0, 8, 4]).
DOOR_IN_THE_WALL = """\
name: tiny
bounds: [0, 0, 8, 4]
boundary: true
start: [1.0, 2.0, 0]
walls:
  - [[4, 0], [4, 1.3]]
  - [[4, 2.7], [4, 4]]
  - [[0, 0], [8, 0], [8, 4], [0, 4], [0, 0]]
doors:
  - line: [[4, 1.3], [4, 2.7]]
    marker: {size: 0.5}
  - line: [[8, 1.4], [8, 2.6]]
    marker: {size: 0.5, center: [8, 2.0], height: 0.3}
"""

#: Three rooms in a row; the second door's room is closed off by a wall at x = 6.
CLOSED_OFF = """\
bounds: [0, 0, 12, 4]
boundary: true
start: [1.0, 2.0, 0]
walls:
  - [[4, 0], [4, 1.3]]
  - [[4, 2.7], [4, 4]]
  - [[6, 0], [6, 4]]
  - [[8, 0], [8, 1.4]]
  - [[8, 2.6], [8, 4]]
doors:
  - {line: [[4, 1.3], [4, 2.7]], marker: {size: 0.5}}
  - {line: [[8, 1.4], [8, 2.6]], marker: {size: 0.5}}
"""

#: The doors listed in the wrong order: the first one listed is behind the second.
OUT_OF_ORDER = CLOSED_OFF.replace("  - [[6, 0], [6, 4]]\n", "").replace(
    "  - {line: [[4, 1.3], [4, 2.7]], marker: {size: 0.5}}\n", "") + \
    "  - {line: [[4, 1.3], [4, 2.7]], marker: {size: 0.5}}\n"

#: A room whose only way on is a gap of 0.8 m between two walls: a Pioneer (0.5 m) passes, a
#: robot 0.9 m across does not; the doors themselves are 1.2 m wide.
NARROW_PASSAGE = """\
bounds: [0, 0, 12, 4]
boundary: true
start: [1.0, 2.0, 0]
walls:
  - [[4, 0], [4, 1.4]]
  - [[4, 2.6], [4, 4]]
  - [[6, 0], [6, 1.6]]
  - [[6, 2.4], [6, 4]]
  - [[8, 0], [8, 1.4]]
  - [[8, 2.6], [8, 4]]
doors:
  - {line: [[4, 1.4], [4, 2.6]], marker: {size: 0.5}}
  - {line: [[8, 1.4], [8, 2.6]], marker: {size: 0.5}}
"""


def world_map(tmp_path: Path, text: str, radius: float = 0.25, name: str = "w.yaml") -> WorldMap:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return get_registry().open_world(path, robot_radius=radius).world_map()


# -- every shipped world and Stage import passes ------------------------------------------------

@pytest.mark.parametrize("world", sorted(get_registry().names("world")))
@pytest.mark.parametrize("robot", sorted(get_registry().names("robot")))
def test_every_shipped_world_passes_for_every_robot(world, robot):
    radius = get_registry().get("robot", robot).radius
    wm = get_registry().open_world(world, robot_radius=radius).world_map()
    assert wm.doors, world
    assert world_problem(wm, radius) is None


@pytest.mark.skipif(not STAGE_WORLDS, reason=f"no Stage worlds at {STAGE} (the shared folder is absent)")
@pytest.mark.parametrize("path", STAGE_WORLDS, ids=lambda p: p.name)
def test_every_stage_import_passes(path):
    radius = get_registry().get("robot", "pioneer3dx").radius
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                     # the importer's notes (extra robots, includes)
        wm = get_registry().open_world(path, robot_radius=radius).world_map()
    assert world_problem(wm, radius) is None


def test_the_docs_example_world_passes_and_can_be_finished(tmp_path):
    wm = world_map(tmp_path, docs_world())
    assert len(wm.doors) == 2 and world_problem(wm, 0.25) is None
    P = np.full((16, 8), 0.6)
    result = run_episode(str(tmp_path / "w.yaml"), "table", P, seed=0, time_limit=300, robot="pioneer3dx")
    assert result.completed                             # both doors crossed on the maze simulator


# -- what it refuses, in one line naming the door and where ----------------------------------

def test_a_door_in_the_boundary_wall_is_refused_naming_it(tmp_path):
    problem = world_problem(world_map(tmp_path, DOOR_IN_THE_WALL), 0.25)
    assert problem == ("doors[1] (the 2nd of 2, line (8, 1.4)-(8, 2.6)) lies in a wall: the wall from (8, 0) "
                       "to (8, 4) runs along it; a door must stand in a gap between walls")


def test_a_door_behind_a_wall_is_refused_with_where_the_robot_is_stopped(tmp_path):
    problem = world_problem(world_map(tmp_path, CLOSED_OFF), 0.25)
    m = re.fullmatch(r"doors\[1\] \(the 2nd of 2, line \(8, 1\.4\)-\(8, 2\.6\)\) cannot be reached from doors\[0\] "
                     r"by the robot \(radius 0\.25 m\): walls or obstacles close it off; the robot's centre gets "
                     r"no nearer than ([\d.]+) m to the line, at \(([\d.]+), ([\d.]+)\)", problem)
    assert m, problem
    assert float(m[1]) == pytest.approx(2.25, abs=0.05) and float(m[2]) == pytest.approx(5.75, abs=0.05)


def test_doors_listed_out_of_order_are_refused(tmp_path):
    problem = world_problem(world_map(tmp_path, OUT_OF_ORDER), 0.25)
    assert problem == ("doors[0] (the 1st of 2, line (8, 1.4)-(8, 2.6)) is reached only through doors[1]'s line, "
                       "which would close doors[1] first; the doors are crossed in the order listed")


def test_a_door_that_cannot_be_cleared_on_its_far_side(tmp_path):
    pocket = CLOSED_OFF.replace("  - [[6, 0], [6, 4]]\n", "  - [[4.4, 0], [4.4, 4]]\n")
    problem = world_problem(world_map(tmp_path, pocket), 0.25)
    assert problem.startswith("doors[0] (the 1st of 2, line (4, 1.3)-(4, 2.7)): the robot (radius 0.25 m) can "
                              "reach its line but not get clear of it by its radius on the far side"), problem


def test_a_start_inside_an_obstacle_and_a_door_too_narrow():
    walls = np.array([[[0, 0], [6, 0]], [[6, 0], [6, 4]], [[6, 4], [0, 4]], [[0, 4], [0, 0]],
                      [[3, 0], [3, 1.8]], [[3, 2.2], [3, 4]]], float)
    door = Door(np.array([[3, 1.8], [3, 2.2]]), np.zeros((4, 2)))
    box = np.array([[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]])
    assert world_problem(WorldMap("w", (0, 0, 6, 4), walls, [box], [door], (1.0, 1.0, 0.0)), 0.25) == \
        "start: the robot (radius 0.25 m) at (1, 1) overlaps the obstacle at (1, 1)"
    problem = world_problem(WorldMap("w", (0, 0, 6, 4), walls, [], [door], (1.0, 1.0, 0.0)), 0.25)
    assert problem.startswith("doors[0] (the 1st of 1, line (3, 1.8)-(3, 2.2)) is too narrow for the robot "
                              "(radius 0.25 m): no point of its line has 0.25 m of room (at most 0.2 m"), problem


def gap_world(gap: float, angle: float, shift: tuple[float, float]) -> WorldMap:
    """A 6 m x 4 m room cut at x = 3 by a wall with a ``gap``, a door at x = 5; turned and moved."""
    segs = [((0, 0), (6, 0)), ((6, 0), (6, 4)), ((6, 4), (0, 4)), ((0, 4), (0, 0)),
            ((3, 0), (3, 2 - gap / 2)), ((3, 2 + gap / 2), (3, 4)), ((5, 0), (5, 1.4)), ((5, 2.6), (5, 4))]
    c, s = math.cos(angle), math.sin(angle)
    turn = np.array([[c, -s], [s, c]])
    move = lambda p: turn @ np.asarray(p, float) + np.asarray(shift)  # noqa: E731
    walls = np.array([[move(a), move(b)] for a, b in segs])
    line = np.array([move((5, 1.4)), move((5, 2.6))])
    pts = walls.reshape(-1, 2)
    start = move((1, 2))
    return WorldMap("gap", (*pts.min(axis=0), *pts.max(axis=0)), walls, [], [Door(line, line.copy())],
                    (float(start[0]), float(start[1]), 0.0))


@settings(max_examples=25, deadline=None, derandomize=True)
@given(gap=st.floats(0.30, 0.70), angle=st.floats(0.0, 2 * math.pi),
       shift=st.tuples(st.floats(-50, 50), st.floats(-50, 50)))
def test_a_gap_the_disc_fits_through_is_never_refused_and_a_clearly_narrower_one_always_is(gap, angle, shift):
    radius = 0.25
    h = radius / CELLS_PER_RADIUS
    problem = world_problem(gap_world(gap, angle, shift), radius)
    if gap >= 2 * radius:
        assert problem is None, (gap, problem)
    elif gap <= 2 * radius - 1.3 * h:
        assert problem is not None and problem.startswith("doors[0] ") and "close it off" in problem


# -- through the commands, for the robot the experiment names ----------------------------------

BIG_ROBOT = """\
import dataclasses
from arbiter_core import hookimpl
from arbiter_core.registry import get_registry

@hookimpl
def arbiter_register(register):
    register.add_robot(dataclasses.replace(get_registry().get("robot", "pioneer3dx"), name="bigbot", radius=0.45))
"""

EXPERIMENT = """\
name: check
robot: {robot}
plugins: [bigrobot]
systems:
  I_D: {{arbiter: idiotypic, params: {{b: 80, k1: 0.65, k2: 0.05}}}}
stages:
  - {{name: s1, world: {world}, systems: [I_D], runs: {{D1: 1}}}}
"""


def one_line(err: str, command: str, *parts: str) -> None:
    assert err.startswith(f"arbiter {command}: error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    for part in parts:
        assert part in err, err


def test_validate_and_run_check_every_world_for_the_experiments_robot(tmp_path, capsys):
    (tmp_path / "bigrobot.py").write_text(BIG_ROBOT)
    (tmp_path / "narrow.yaml").write_text(NARROW_PASSAGE)
    (tmp_path / "wall.yaml").write_text(DOOR_IN_THE_WALL)
    cfg = tmp_path / "e.yaml"
    cfg.write_text(EXPERIMENT.format(robot="pioneer3dx", world=tmp_path / "narrow.yaml"))
    assert cli.main(["validate", str(cfg)]) == 0
    assert "every world checked for robot 'pioneer3dx'" in capsys.readouterr().out
    cfg.write_text(EXPERIMENT.format(robot="bigbot", world=tmp_path / "narrow.yaml"))
    assert cli.main(["validate", str(cfg)]) == 2
    one_line(capsys.readouterr().err, "validate", "e.yaml:7:", "stages[0].world: world '", "narrow.yaml', robot 'bigbot'",
             "doors[1] (the 2nd of 2, line (8, 1.4)-(8, 2.6)) cannot be reached from doors[0] by the robot "
             "(radius 0.45 m)")
    cfg.write_text(EXPERIMENT.format(robot="pioneer3dx", world=tmp_path / "wall.yaml"))
    out = tmp_path / "out"
    assert cli.main(["run", str(cfg), "--out", str(out)]) == 2
    one_line(capsys.readouterr().err, "run", "doors[1] (the 2nd of 2, line (8, 1.4)-(8, 2.6)) lies in a wall")
    assert not out.exists()


def test_render_checks_the_world_for_the_named_robot(tmp_path, capsys, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "bigrobot.py").write_text(BIG_ROBOT)
    (tmp_path / "narrow.yaml").write_text(NARROW_PASSAGE)
    (tmp_path / "wall.yaml").write_text(DOOR_IN_THE_WALL)
    import bigrobot
    original = get_registry()
    set_registry(registry_from_plugins([bigrobot], entry_points=True))
    try:
        image = tmp_path / "map.png"
        assert cli.main(["render", str(tmp_path / "narrow.yaml"), "-o", str(image)]) == 0
        assert image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        image.unlink()
        capsys.readouterr()
        assert cli.main(["render", str(tmp_path / "narrow.yaml"), "--robot", "bigbot", "-o", str(image)]) == 2
        one_line(capsys.readouterr().err, "render", "narrow.yaml: for robot 'bigbot': doors[1]", "(radius 0.45 m)",
                 "(--no-check draws it anyway)")
        assert cli.main(["render", str(tmp_path / "wall.yaml"), "-o", str(image)]) == 2
        one_line(capsys.readouterr().err, "render", "doors[1] (the 2nd of 2, line (8, 1.4)-(8, 2.6)) lies in a wall")
        assert sorted(p.name for p in tmp_path.iterdir() if p.suffix == ".png") == []   # nothing drawn
        assert cli.main(["render", str(tmp_path / "wall.yaml"), "--no-check", "-o", str(image)]) == 0
        assert image.exists()
    finally:
        set_registry(original)


def test_render_writes_under_results_by_default(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["render", "M1"]) == 0
    assert capsys.readouterr().out.strip() == str(Path("results") / "worlds" / "M1.png")
    assert [p.name for p in tmp_path.iterdir()] == ["results"]
    assert (tmp_path / "results" / "worlds" / "M1.png").read_bytes()[:4] == b"\x89PNG"
    assert "/results/" in (ROOT / ".gitignore").read_text().splitlines()


def test_a_world_out_of_scale_is_refused_before_anything_is_allocated(tmp_path, capsys):
    """A coordinate typed a million times too large made the simulator's collision grid take the
    machine's memory; the world is refused in one line naming the entry."""
    (tmp_path / "far.yaml").write_text("start: [1, 2, 0]\nwalls:\n  - [[0, 0], [4, 0]]\n  - [[0, 4], [4000000000, 4]]\n")
    cfg = tmp_path / "e.yaml"
    cfg.write_text(EXPERIMENT.format(robot="pioneer3dx", world=tmp_path / "far.yaml").replace("plugins: [bigrobot]\n", ""))
    assert cli.main(["validate", str(cfg)]) == 2
    one_line(capsys.readouterr().err, "validate", "far.yaml:4: walls[1]: (4e+09, 4) makes the world 4e+09 m x 4 m; "
             "the maze simulator takes worlds of at most 1000 m a side")
    assert cli.main(["render", str(tmp_path / "far.yaml"), "-o", str(tmp_path / "far.png")]) == 2
    one_line(capsys.readouterr().err, "render", "walls[1]")
    assert not (tmp_path / "far.png").exists()


@pytest.mark.skipif(not STAGE_WORLDS, reason=f"no Stage worlds at {STAGE} (the shared folder is absent)")
def test_a_refused_stage_world_with_notes_gets_one_line_and_an_accepted_one_keeps_its_notes(tmp_path, capsys):
    """simple.world has two robots (a note); with the first one's start moved into the cave's
    walls, validate, run and render refuse it in the one line of the refusal, without the note."""
    folder = tmp_path / "stage"
    shutil.copytree(STAGE, folder)
    lines = (STAGE / "simple.world").read_text(encoding="utf-8").splitlines(keepends=True)
    assert lines[45].strip() == "pose [ -6.946 -6.947 0 45.000 ]"
    (folder / "bad.world").write_text("".join(lines[:45] + ["  pose [ 0 0 0 45 ]\n"] + lines[46:]), encoding="utf-8")
    cfg = tmp_path / "e.yaml"
    cfg.write_text(EXPERIMENT.format(robot="pioneer3dx", world=folder / "bad.world").replace("plugins: [bigrobot]\n", ""))
    assert cli.main(["validate", str(cfg)]) == 2
    one_line(capsys.readouterr().err, "validate", "bad.world:42: start: the robot (radius 0.25 m) at (0, 0) overlaps")
    out = tmp_path / "out"
    assert cli.main(["run", str(cfg), "--out", str(out)]) == 2
    one_line(capsys.readouterr().err, "run", "bad.world:42: start:")
    assert not out.exists()
    image = tmp_path / "bad.png"
    assert cli.main(["render", str(folder / "bad.world"), "-o", str(image)]) == 2
    one_line(capsys.readouterr().err, "render", "bad.world:42: start:")
    assert not image.exists()
    assert cli.main(["render", str(folder / "simple.world"), "-o", str(image)]) == 0
    assert capsys.readouterr().err == "arbiter: warning: simple.world: 2 robots; the first one is simulated, the others are ignored\n"
