"""The indexed laser scan against its numpy oracle in the real worlds: the shared Stage files
and the mazes, at random poses (free or not), headings, fans and ranges, and at origins almost
on a wall's line, where the culling's bound takes its exact, per-wall form. Twin == oracle, bit
for bit."""
from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import arbiter_core as ac
from arbiter_core import kernels
from arbiter_maze import kernels as maze_kernels
from arbiter_maze.raycast import CULL_ABOVE

STAGE = Path(__file__).resolve().parents[1].parent / "shared" / "stage"
STAGE_WORLDS = ["simple.world", "autolab.world", "uoa_robotics_lab.world"]
compiled = pytest.mark.skipif(not kernels.numba_present(), reason="numba is not installed: no twins")
needs_stage = pytest.mark.skipif(not (STAGE / "simple.world").is_file(),
                                 reason=f"the shared Stage files are not at {STAGE}")


@functools.lru_cache(maxsize=None)
def world(name: str):
    return ac.get_registry().open_world(str(STAGE / name) if name.endswith(".world") else name, time_limit=1e9)


def twin_and_oracle(sim, closed, ox, oy, heading, bearings, R, cull) -> tuple[np.ndarray, np.ndarray]:
    rc = sim._static.caster
    plan = rc._plan_of(bearings)
    a = heading + plan.centre
    args = (rc.walls.arrays, rc.index, rc.doors.arrays, closed, ox, oy, math.cos(a), math.sin(a),
            math.cos(heading), math.sin(heading), plan.inv_step, plan.off_top, plan.off_bot, plan.m_x, plan.m_y,
            R, cull)
    fast, slow = np.empty(plan.n), np.empty(plan.n)
    maze_kernels.scan_uniform.twin(*args, fast)
    maze_kernels.scan_uniform.oracle(*args, slow)
    return fast, slow


fans = st.tuples(st.sampled_from([16, 90, 181, 361]), st.floats(0.05, math.pi / 2))


@compiled
@needs_stage
@settings(max_examples=30, deadline=None)
@given(st.sampled_from(STAGE_WORLDS + ["M1", "M2"]), st.integers(0, 2**32 - 1), fans,
       st.sampled_from([2.0, 5.6, 8.0, 30.0]))
def test_the_scan_in_the_stage_worlds_and_mazes_is_the_oracles(name, seed, fan, R):
    sim = world(name)
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = sim.world.bounds
    closed = rng.random(sim.n_doors) < 0.5
    bearings = np.linspace(-fan[1], fan[1], fan[0])
    for _ in range(8):
        x, y = rng.uniform(x0 - 1, x1 + 1), rng.uniform(y0 - 1, y1 + 1)       # outside the index's grid too
        for cull in {len(sim._static.caster) > CULL_ABOVE, bool(rng.random() < 0.5)}:
            fast, slow = twin_and_oracle(sim, closed, x, y, rng.uniform(-4, 4), bearings, R, cull)
            assert np.array_equal(fast, slow)


@compiled
@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["M1", "autolab.world", "uoa_robotics_lab.world"]), st.integers(0, 2**32 - 1),
       st.floats(-3.0, 4.0), st.floats(-11.5, -3.0), st.booleans())
def test_origins_almost_on_a_walls_line_scan_as_the_oracle(name, seed, t, log_offset, behind):
    """Within S_SAFE of a wall's line (and on either side of it) the lower bound is each wall's own."""
    if name.endswith(".world") and not (STAGE / name).is_file():
        pytest.skip(f"the shared Stage files are not at {STAGE}")
    sim = world(name)
    rng = np.random.default_rng(seed)
    F = sim._static.caster.walls.arrays[0]
    e = int(rng.integers(F.shape[1]))
    offset = (-1.0 if behind else 1.0) * 10.0 ** log_offset                  # along the free-side normal
    x = F[0, e] + t * F[6, e] + offset * F[4, e]
    y = F[2, e] + t * F[7, e] + offset * F[5, e]
    closed = rng.random(sim.n_doors) < 0.5
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 181)
    for heading in rng.uniform(-4, 4, 4):
        fast, slow = twin_and_oracle(sim, closed, x, y, heading, bearings, 8.0, False)
        assert np.array_equal(fast, slow)


@compiled
def test_the_twins_division_is_numpys_at_zero():
    """A beam parallel to an edge divides by zero: an infinity of the denominator's sign, as numpy."""
    divide = kernels.compiled(maze_kernels.divide)
    with np.errstate(divide="ignore"):
        for den in (0.0, -0.0, 1e-300, -2.5, 3.0):
            assert divide(2.0, den) == np.float64(2.0) / np.float64(den) == maze_kernels.divide(2.0, den)
