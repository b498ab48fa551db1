"""The shipped mazes M1 and M2, the YAML world format's validation, and rendering."""
from __future__ import annotations

import textwrap

import numpy as np
import pytest

from arbiter_core import ArbiterInputError
from arbiter_core.views.plotting import render_world
from arbiter_maze import M1, M2, MazeSim, load_yaml_world, world_path
from arbiter_maze.raycast import RayCaster
from arbiter_maze.reference import reference_tour


@pytest.mark.parametrize("factory, rooms", [(M1, 6), (M2, 8)])
def test_the_mazes_load_and_are_sound(factory, rooms):
    sim = factory()
    world = sim.world
    assert sim.n_doors == rooms - 1
    x, y, _ = world.start
    assert world.blocked_by(x, y, 0.25) is None
    for door in world.doors:
        assert 1.2 - 1e-9 <= door.width <= 1.4 + 1e-9             # room for a 0.5 m robot
        # the marker square sits in the doorway, centred on the crossing line
        assert np.allclose(door.marker.mean(axis=0), door.line.mean(axis=0))
        # the doorway's ends are wall ends (jambs): the line spans wall to wall
        for end in door.line:
            d = np.min(np.hypot(*(world.walls.reshape(-1, 2) - end).T))
            assert d < 1e-9
        # its approaches are clear: the robot fits on its axis up to 1.2 m either side
        a, b = door.line
        u = (b - a) / door.width
        for dist in np.arange(-1.2, 1.25, 0.1):
            p = 0.5 * (a + b) + dist * np.array([-u[1], u[0]])
            assert world.blocked_by(p[0], p[1], 0.25) is None, (door.label, dist)


@pytest.mark.parametrize("factory", [M1, M2])
def test_each_exit_is_hidden_from_its_entrance(factory):
    """Design rule: from the middle of door k the marker of door k+1 is out of sight, so the
    robot has to search the room (M1 rooms 2-5, M2 rooms 2-7)."""
    world = factory().world
    edges, _ = world.solid_edges()
    rc = RayCaster(edges)
    centres = [d.marker_center for d in world.doors]
    for (ax, ay), (bx, by) in zip(centres, centres[1:]):
        assert not rc.clear(ax, ay, bx, by)


def test_a_reactive_controller_finishes_both_mazes_m2_taking_longer():
    times = {}
    for factory in (M1, M2):
        sim = factory()
        runs = [reference_tour(sim, seed) for seed in range(3)]
        assert all(r.completed for r in runs), [(r.time, r.doors_crossed) for r in runs]
        assert all(r.doors_crossed == sim.n_doors for r in runs)
        times[sim.name] = np.mean([r.time for r in runs])
    assert 30 < times["M1"] < times["M2"] < 600


# -- the YAML format ------------------------------------------------------------------------

GOOD = """\
name: tiny
start: [1, 1, 0]
walls:
  - [[0, 0], [4, 0], [4, 3], [0, 3], [0, 0]]
  - [[2, 0], [2, 1.0]]
  - [[2, 2.2], [2, 3]]
obstacles:
  - {center: [3, 2.3], size: [0.4, 0.4], angle: 30}
  - {polygon: [[0.5, 2], [1.2, 2], [0.8, 2.6]]}
doors:
  - line: [[2, 1.0], [2, 2.2]]
    marker: {size: 0.4}
"""


def write(tmp_path, text, name="w.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_a_good_world(tmp_path):
    w = load_yaml_world(write(tmp_path, GOOD))
    assert w.name == "tiny" and w.bounds == (0.0, 0.0, 4.0, 3.0)
    assert len(w.walls) == 6 and len(w.obstacles) == 2 and len(w.doors) == 1
    assert w.doors[0].marker_height == pytest.approx(0.4)
    assert w.start == (1.0, 1.0, 0.0)
    for poly in w.obstacles:                                     # counter-clockwise
        x, y = poly[:, 0], poly[:, 1]
        assert np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) > 0


@pytest.mark.parametrize("change, message", [
    (("start: [1, 1, 0]", "start: [3, 2.3, 0]"), r"w.yaml:2: start: the robot \(radius 0.25 m\) at \(3, 2.3\) overlaps obstacles\[0\]"),
    (("start: [1, 1, 0]", "start: [0.1, 1, 0]"), r"w.yaml:2: start: .* overlaps walls\[0\]"),
    (("    marker: {size: 0.4}\n", ""), r"w.yaml:11: doors\[0\]: missing required key 'marker'"),
    (("marker: {size: 0.4}", "marker: {sise: 0.4}"), r"w.yaml:12: doors\[0\].marker.sise: unknown key 'sise'; did you mean 'size'\?"),
    (("marker: {size: 0.4}", "marker: {height: 0.4}"), r"w.yaml:12: doors\[0\].marker: missing required key 'size'"),
    (("marker: {size: 0.4}", "marker: {size: 0.4, center: [1, 1.6]}"),
     r"doors\[0\].marker.center: the marker at \(1, 1.6\) is not in the doorway"),
    (("  - [[2, 0], [2, 1.0]]", "  - [[2, 0], [2, 0]]"), r"w.yaml:5: walls\[1\]\[1\]: zero-length wall segment"),
    (("name: tiny", "name: tiny\nobstacels: []"), r"w.yaml:2: obstacels: unknown key 'obstacels'; did you mean 'obstacles'\?"),
    (("start: [1, 1, 0]\n", ""), r"w.yaml:1: missing required key 'start'"),
    (("size: [0.4, 0.4]", "size: [0.4, -1]"), r"obstacles\[0\].size\[1\]: expected a positive number"),
    (("[[0.5, 2], [1.2, 2], [0.8, 2.6]]", "[[0.5, 2], [1.2, 2.8], [1.2, 2], [0.5, 2.4]]"), r"crosses itself"),
    (("line: [[2, 1.0], [2, 2.2]]", "line: [[2, 1.0], [2, 1.0]]"), r"doors\[0\].line: the door line has zero length"),
    (("start: [1, 1, 0]", "start: [1, one, 0]"), r"w.yaml:2: start\[1\]: expected a finite number, got a string 'one'"),
    (("name: tiny", "name: tiny\n  bad: [indent"), r"w.yaml:\d+: not valid YAML"),
])
def test_validation_errors_name_file_line_and_path(tmp_path, change, message):
    path = write(tmp_path, GOOD.replace(*change))
    with pytest.raises(ArbiterInputError, match=message):
        MazeSim(load_yaml_world(path))


def test_narrow_doorways_are_refused_for_big_robots(tmp_path):
    world = load_yaml_world(write(tmp_path, GOOD))
    MazeSim(world, robot_radius=0.5)
    with pytest.raises(ArbiterInputError, match=r"w.yaml:11: doors\[0\].line: the doorway is 1.2 m wide"):
        MazeSim(world, robot_radius=0.61)


def test_shipped_files_exist():
    for name in ("M1", "M2"):
        assert world_path(name).is_file()
    with pytest.raises(ArbiterInputError, match="not found"):
        load_yaml_world(world_path("M3"))


# -- rendering --------------------------------------------------------------------------

def test_render_world_writes_a_picture(tmp_path):
    sim = M1()
    path = render_world(sim.world_map(), tmp_path / "m1.png",
                        trajectories=[("run", np.array([[1.5, 1.5], [3.0, 2.0], [6.0, 4.6]]))], title="M1")
    from PIL import Image
    with Image.open(path) as img:
        assert img.size[0] > 400 and img.size[1] > 200
        rgb = np.asarray(img.convert("RGB"))
    # the cyan marker squares are drawn
    cyan = (rgb[:, :, 0] < 60) & (rgb[:, :, 1] > 200) & (rgb[:, :, 2] > 200)
    assert cyan.sum() > 50
    with pytest.raises(ArbiterInputError, match="trajectory 'bad'"):
        render_world(sim.world_map(), tmp_path / "x.png", trajectories=[("bad", np.zeros(3))])


def test_m1_mirror_is_m1_reflected_left_to_right():
    from arbiter_core.registry import get_registry
    a, b = (get_registry().open_world(w).world_map() for w in ("M1", "M1-mirror"))
    flip = np.array([-1.0, 1.0])

    def reflect(p):
        return np.asarray(p, float) * flip + np.array([21.0, 0.0])
    assert b.bounds == a.bounds and len(b.walls) == len(a.walls) and len(b.doors) == len(a.doors) == 5
    def segments(walls):
        return sorted(tuple(sorted(tuple(np.round(p, 9)) for p in w)) for w in walls)
    assert segments(reflect(w) for w in a.walls) == segments(b.walls)
    for da, db in zip(a.doors, b.doors):
        assert np.allclose(sorted(map(tuple, reflect(da.line))), sorted(map(tuple, db.line)))
    for oa, ob in zip(a.obstacles, b.obstacles):
        assert np.allclose(sorted(map(tuple, np.round(reflect(oa), 9))), sorted(map(tuple, np.round(ob, 9))))
    assert b.start[:2] == (21.0 - a.start[0], a.start[1])
