"""Player/Stage world import: the real files in ../shared/stage, and small hand-made ones."""
from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from arbiter_core import ArbiterInputError, get_registry
from arbiter_maze import MazeSim
from arbiter_maze.bitmap import bitmap_geometry, merged_rectangles, outline_edges
from arbiter_maze.stage import load_stage_world

STAGE = Path(__file__).resolve().parents[1].parent / "shared" / "stage"
needs_stage = pytest.mark.skipif(not (STAGE / "simple.world").is_file(),
                                 reason=f"the shared Stage files are not at {STAGE}")


def load(path) -> tuple:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        world = load_stage_world(path)
    return world, [str(w.message) for w in caught]


# -- the shared files -----------------------------------------------------------------------

@needs_stage
@pytest.mark.parametrize("name, bounds, start", [
    ("simple.world", (-8, -8, 8, 8), (-6.946, -6.947, 45.0)),
    ("autolab.world", (-10, -10, 10, 10), None),
    ("uoa_robotics_lab.world", (-3.135, -7.85, 3.135, 7.85), (0.0, 0.0, 0.0)),
])
def test_shared_worlds(name, bounds, start):
    world, notes = load(STAGE / name)
    assert world.bounds == pytest.approx(bounds, abs=1e-9)        # the floorplan's size, centred on its pose
    for bm in world.bitmaps:                                       # geometry stays inside the declared box
        assert bm.edges[..., 0].min() >= bounds[0] - 1e-9 and bm.edges[..., 0].max() <= bounds[2] + 1e-9
        assert bm.edges[..., 1].min() >= bounds[1] - 1e-9 and bm.edges[..., 1].max() <= bounds[3] + 1e-9
    if start is not None:
        assert world.start == pytest.approx((start[0], start[1], math.radians(start[2])))
    x, y, _ = world.start
    assert world.blocked_by(x, y, 0.25) is None                    # the robot starts free
    sim = get_registry().open_world(str(STAGE / name))
    assert sim.pose == world.start and sim.dt == pytest.approx(0.1)
    # the boundary box closes the world: every ray hits something within its diagonal
    diag = math.hypot(bounds[2] - bounds[0], bounds[3] - bounds[1])
    scan = sim.range_scan(np.linspace(-math.pi, math.pi, 361)[:-1], diag + 1)
    assert np.all(scan < diag + 1)
    # the robot can drive a little
    sim.step(0.0, 1.0)
    assert not sim.collided


@needs_stage
def test_simple_world_notes_and_pixels():
    world, notes = load(STAGE / "simple.world")
    assert any("2 robots" in n for n in notes)
    (bm,) = world.bitmaps
    img = np.asarray(Image.open(STAGE / "bitmaps" / "cave.png").convert("RGB"))[:, :, 0]
    h, w = img.shape
    rng = np.random.default_rng(1)
    for i, j in zip(rng.integers(0, h, 300), rng.integers(0, w, 300)):
        x = -8 + (j + 0.5) * 16 / w                                 # pixel centre, y flipped
        y = 8 - (i + 0.5) * 16 / h
        assert bm.contains(x, y) == (img[i, j] <= 127)
    # the laser agrees with the exact dense cast through the bitmap's outline
    sim = MazeSim(world)
    b = np.linspace(-math.pi / 2, math.pi / 2, 181)
    fast = sim.range_scan(b, 8.0)
    exact = sim._caster.cast(*sim.pose[:2], b + sim.pose[2], 8.0)
    assert np.max(np.abs(fast - exact)) < 1e-9


@needs_stage
def test_autolab_missing_include_is_noted_not_fatal():
    world, notes = load(STAGE / "autolab.world")
    assert any('include "chatterbox.inc" not found' in n and n.startswith("autolab.world:") for n in notes)
    assert any("unknown model type 'cb'" in n for n in notes)
    assert any("no position model" in n for n in notes)
    assert world.notes == tuple(notes)


# -- hand-made files --------------------------------------------------------------------------

def png(path: Path, rows: list[str]) -> None:
    """'#' = black (obstacle), '.' = white, 'r' = pure red (free: red channel 255)."""
    colours = {"#": (0, 0, 0), ".": (255, 255, 255), "r": (255, 0, 0), "g": (127, 255, 255)}
    arr = np.array([[colours[c] for c in row] for row in rows], dtype=np.uint8)
    Image.fromarray(arr, "RGB").save(path)


INC = '''
define floorplan model ( color "gray" boundary 1 )
define base position ( size [0.4 0.4] )
define bot base ( color "red" )
define marker model ( color "cyan" size [0.3 0.3 0.2] )
'''


def test_bitmap_stretch_flip_and_red_rule(tmp_path):
    # 4 x 2 pixels stretched over 8 m x 2 m: non-uniform (2 m by 1 m per pixel)
    png(tmp_path / "m.png", ["#r..", ".g.#"])
    (tmp_path / "defs.inc").write_text(INC)
    (tmp_path / "w.world").write_text('include "defs.inc"\n'
                                      'floorplan( bitmap "m.png" size [8 2 1] pose [1 0 0 0] )\n'
                                      'bot( pose [0 0.5 90] )\n')
    world, _ = load(tmp_path / "w.world")
    (bm,) = world.bitmaps
    # top-left pixel occupied: x in [-3, -1], y in [0, 1]; red pixel free; (127, ...) occupied
    assert bm.contains(-2, 0.5) and not bm.contains(0, 0.5) and bm.contains(0, -0.5)
    assert bm.contains(4, -0.5) and not bm.contains(4, 0.5)
    assert world.bounds == (-3.0, -1.0, 5.0, 1.0)
    assert world.start == pytest.approx((0.0, 0.5, math.pi / 2))   # 2.x pose [x y yaw]
    assert len(world.walls) == 4                                  # boundary 1 from the define


def test_cyan_model_becomes_a_door_across_its_doorway(tmp_path):
    # a 10 x 4 room split by a wall at x = 5 with a 1.5 m gap (y in [1, 2.5]) holding a marker
    png(tmp_path / "room.png", ["." * 10] * 4)
    (tmp_path / "defs.inc").write_text(INC)
    (tmp_path / "w.world").write_text('''include "defs.inc"
floorplan( bitmap "room.png" size [10 4] pose [5 2 0 0] )
model( size [0.2 1.0] pose [5 0.5 0 0] )
model( size [0.2 1.5] pose [5 3.25 0 0] )
marker( pose [5 1.75 0 0] )
bot( pose [1 1.75 0 0] )
''')
    world, _ = load(tmp_path / "w.world")
    (door,) = world.doors
    assert door.line[:, 0] == pytest.approx([5, 5])
    assert sorted(door.line[:, 1]) == pytest.approx([1.0, 2.5])
    assert door.marker_center == (5.0, 1.75) and door.marker_height == pytest.approx(0.2)
    assert len(world.obstacles) == 2                               # the marker is not an obstacle
    sim = MazeSim(world)
    assert [m.marker for m in sim.visible_markers(math.radians(60), 8.0)] == [0]
    while not sim.done and sim.time < 20:
        sim.step(0.5, 0.0)
    assert sim.completed
    (tmp_path / "w.world").write_text((tmp_path / "w.world").read_text().replace(
        "marker( pose [5 1.75 0 0] )", "marker( pose [5 1.75 0 0] size [0.2 0.2 -0.5] )"))
    with pytest.raises(ArbiterInputError, match=r"^w.world:5: size: expected x > 0, y > 0 and z >= 0, got 0.2 0.2 -0.5$"):
        load_stage_world(tmp_path / "w.world")           # a marker's height below the floor


@pytest.mark.parametrize("text, message", [
    ('floorplan( bitmap "nope.png" size [4 4] )\n', r"w.world:1: bitmap 'nope.png' not found"),
    ('floorplan( size [4 4] \n', r"w.world:1: malformed world file: unclosed '\('"),
    ('floorplan( name "x )\n', r"w.world:1: malformed world file: an unterminated string"),
    ('\n\ngizmo( size [1 1] pose [0 0 0 0] )\n', r"w.world:3: unknown model type 'gizmo'"),
    ('define a b ( size [1 1] )\n\na( pose [1 1 0 0] )\n', r"w.world:3: unknown model type 'a'"),
    ('define a a ( size [1 1] )\na( pose [1 1 0 0] )\n', r"w.world:1: define 'a' derives from itself"),
    ('floorplan( bitmap "m.png" size [4] )\n', r"w.world:1: size: expected \[x y z\] or \[x y\]"),
    ('floorplan( bitmap "m.png" )\n', r"w.world:1: model 'floorplan' has a bitmap but no size"),
    ('define ( )\n', r"w.world:1: malformed world file: expected a name after define"),
    ('floorplan( bitmap "m.png" size [4 0 1] )\n', r"w.world:1: size: expected x > 0, y > 0 and z >= 0, got 4 0 1$"),
])
def test_errors_name_the_file_and_line(tmp_path, text, message):
    png(tmp_path / "m.png", ["#."])
    (tmp_path / "w.world").write_text(text)
    with pytest.raises(ArbiterInputError, match=message):
        load_stage_world(tmp_path / "w.world")


def test_unknown_types_without_geometry_are_skipped(tmp_path):
    png(tmp_path / "m.png", ["...", "...", "..."])
    (tmp_path / "w.world").write_text('include "gone.inc"\nfloorplan( bitmap "m.png" size [6 6] )\n'
                                      'robotish( name "r0" pose [1 1 0 0] )\nposition( pose [0 0 0 0] )\n')
    world, notes = load(tmp_path / "w.world")
    assert notes[0] == 'w.world:1: include "gone.inc" not found; skipped'
    assert "w.world:3: unknown model type 'robotish' without geometry; ignored" in notes
    assert world.start == (0.0, 0.0, 0.0)


# -- bitmap geometry ----------------------------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.integers(1, 12), st.integers(0, 2**32 - 1))
def test_outline_and_rectangles_describe_the_same_pixels(h, w, seed):
    occ = np.random.default_rng(seed).random((h, w)) < 0.4
    rects = merged_rectangles(occ)
    painted = np.zeros_like(occ, dtype=int)
    for u0, v0, u1, v1 in rects:
        painted[v0:v1, u0:u1] += 1
    assert np.array_equal(painted, occ.astype(int))               # a partition of the occupied pixels
    geo = bitmap_geometry(occ, (w * 0.5, h * 0.25), (1.0, -2.0, 0.3), "test")
    # each outline edge has an occupied pixel on its left and a free one on its right
    for (a, b) in geo.edges:
        mid, d = 0.5 * (a + b), (b - a) / np.hypot(*(b - a))
        left = mid + 1e-6 * np.array([-d[1], d[0]])
        right = mid - 1e-6 * np.array([-d[1], d[0]])
        assert geo.contains(*left) and not geo.contains(*right)
    # and the outline's total length is the number of occupied/free pixel sides
    grid = outline_edges(occ)
    sides = np.sum(np.hypot(*(grid[:, 1] - grid[:, 0]).T))
    padded = np.pad(occ, 1)
    expect = np.sum(padded[1:, :] != padded[:-1, :]) + np.sum(padded[:, 1:] != padded[:, :-1])
    assert sides == pytest.approx(expect)
