"""The compiled kernels against their numpy oracles: each kernel's ``oracle`` and ``twin``
called directly on random inputs give the same bits, and a reduced paper protocol run under
both (ARBITER_KERNELS=numba and =numpy) records the same runs and traces."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import arbiter_core as ac
from arbiter_core import kernels
from arbiter_core.doors import update_doors
from arbiter_core.geometry import dist_point_segment, wrap
from arbiter_core.immune import STIMULATIONS, match, network_step, stimulation_code
from arbiter_maze import kernels as maze_kernels
from arbiter_maze.geometry import two_sided
from arbiter_maze.raycast import RayCaster
from arbiter_pioneer import kernels as pioneer_kernels

ROOT = Path(__file__).resolve().parents[1]
compiled = pytest.mark.skipif(not kernels.numba_present(), reason="numba is not installed: no twins")
coord = st.floats(-6.0, 6.0, allow_nan=False)


def same(k, *args, copy=()):
    """``k``'s twin and oracle on the same arguments: (twin's result, oracle's result, the
    arguments at positions ``copy`` as each left them)."""
    a = [x.copy() if i in copy else x for i, x in enumerate(args)]
    b = [x.copy() if i in copy else x for i, x in enumerate(args)]
    return k.twin(*a), k.oracle(*b), [a[i] for i in copy], [b[i] for i in copy]


def _plus_one(x):
    return x + 1.0


def _minus_one(x):
    return x - 1.0


@compiled
def test_a_kernel_runs_its_twin_when_compiled_and_its_oracle_otherwise():
    """The one switch: ARBITER_KERNELS (read once), or kernels.running() for a block."""
    k = kernels.Kernel(_plus_one, oracle=_minus_one)
    assert k.twin(1.0) == 2.0 and k.oracle(1.0) == 0.0
    assert k(1.0) == (2.0 if kernels.COMPILED else 0.0)
    with kernels.running("numpy"):
        assert k(1.0) == 0.0
        with kernels.running("numba"):
            assert k(1.0) == 2.0
        assert k(1.0) == 0.0
    assert k(1.0) == (2.0 if kernels.COMPILED else 0.0)
    with pytest.raises(ac.ArbiterInputError, match="expected one of numba, numpy, got 'fast'"):
        with kernels.running("fast"):
            pass


def others(pres):
    return np.array(sorted(j for j in pres.presenting if j != pres.dominant), dtype=np.int64)


@st.composite
def scenes(draw):
    """Random two-sided walls and doors (some closed), an origin, a heading and a laser or sonar fan."""
    segs = np.array(draw(st.lists(st.tuples(coord, coord, coord, coord), min_size=0, max_size=30)),
                    dtype=float).reshape(-1, 2, 2)
    doors = np.array(draw(st.lists(st.tuples(coord, coord, coord, coord), min_size=0, max_size=4)),
                     dtype=float).reshape(-1, 2, 2)
    closed = np.array(draw(st.lists(st.booleans(), min_size=len(doors), max_size=len(doors))), dtype=np.bool_)
    ox, oy, heading = draw(coord), draw(coord), draw(st.floats(-4.0, 4.0))
    n = draw(st.sampled_from([16, 31, 181]))
    half = draw(st.floats(0.1, math.pi / 2))
    return segs, doors, closed, ox, oy, heading, np.linspace(-half, half, n), draw(st.floats(0.5, 10.0))


def scan_args(rc: RayCaster, closed, ox, oy, heading, bearings, R, cull):
    plan = rc._plan_of(bearings)
    a = heading + plan.centre
    return (rc.walls.arrays, rc.index, rc.doors.arrays, closed, ox, oy, math.cos(a), math.sin(a),
            math.cos(heading), math.sin(heading), plan.inv_step, plan.off_top, plan.off_bot, plan.m_x, plan.m_y,
            R, cull, np.empty(plan.n))


@compiled
@settings(max_examples=120, deadline=None)
@given(scenes(), st.booleans())
def test_scans_are_bit_identical(scene, cull):
    """The indexed scan (walls nearest first, the ones behind passed over), the casts and the
    line of sight, walls and closed doors: the twin's bits are the oracle's."""
    segs, doors, closed, ox, oy, heading, bearings, R = scene
    rc = RayCaster(two_sided(segs), doors)
    for b in (bearings, bearings[::-1].copy()):
        *_, (fast,), (slow,) = same(maze_kernels.scan_uniform, *scan_args(rc, closed, ox, oy, heading, b, R, cull),
                                    copy=(17,))
        assert np.array_equal(fast, slow)
    angles = heading + bearings[::3]
    ux, uy = np.cos(angles), np.sin(angles)
    W, D = rc.walls.arrays, rc.doors.arrays
    fast, slow, *_ = same(maze_kernels.cast, W, D, closed, ox, oy, ux, uy, R)
    assert np.array_equal(fast, slow)
    ox_r, oy_r = ox + 0.1 * np.cos(angles), oy + 0.1 * np.sin(angles)
    fast, slow, *_ = same(maze_kernels.cast_from, W, D, closed, ox_r, oy_r, ux, uy, R)
    assert np.array_equal(fast, slow)
    fast, slow, *_ = same(maze_kernels.clear, W, D, closed, ox, oy, R * math.cos(heading), R * math.sin(heading))
    assert fast is slow or fast == slow


@compiled
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["M1", "M2"]))
def test_the_indexed_scan_in_the_mazes_is_the_oracles(seed, world):
    """At random free poses in M1 and M2, doors closed at random: the 181-beam scan's bits."""
    sim = ac.get_registry().open_world(world, time_limit=1e9)
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = sim.world.bounds
    closed = rng.random(sim.n_doors) < 0.5
    rc = sim._static.caster
    bearings = np.linspace(-math.pi / 2, math.pi / 2, 181)
    for _ in range(10):
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        *_, (fast,), (slow,) = same(maze_kernels.scan_uniform,
                                    *scan_args(rc, closed, x, y, rng.uniform(-4, 4), bearings, 8.0, False),
                                    copy=(17,))
        assert np.array_equal(fast, slow)


@compiled
@settings(max_examples=200, deadline=None)
@given(st.floats(-1e6, 1e6, allow_nan=False), st.lists(coord, min_size=6, max_size=6))
def test_scalar_geometry_compiles_to_the_same_bits(a, pts):
    assert kernels.compiled(wrap)(a) == wrap(a)
    assert kernels.compiled(dist_point_segment)(*pts) == dist_point_segment(*pts)


def drive(path, commands, noise):
    """The M1 simulator driven by ``commands`` with every kernel on ``path``: the trajectory,
    door states and a final sonar and camera reading."""
    s = ac.get_registry().open_world("M1", time_limit=1e9, actuation_noise=noise)
    s.reset(seed=3)
    out = []
    with kernels.running(path):
        for v, w in commands:
            out.append((s.step(v, w), s.pose, s.odometer, s.doors_closed, s.completed))
            if s.done:
                break
        sonar = np.linspace(-0.3, 0.3, 5)
        offsets = np.column_stack([np.full(5, -0.2), np.linspace(-0.1, 0.1, 5)])
        out.append((s.range_scan(sonar, 5.0, offset=offsets).tolist(),
                    [(m.marker, m.bearing, m.distance) for m in s.visible_markers(math.radians(60), 8.0)]))
    return out


@compiled
@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-2.0, 2.0), st.floats(-3.0, 3.0)), min_size=1, max_size=120),
       st.sampled_from([0.0, 0.1]))
def test_physics_steps_are_bit_identical(commands, noise):
    """Kinematics, collisions and doors: the same poses, odometer and door states step by step."""
    assert drive("numba", commands, noise) == drive("numpy", commands, noise)


@compiled
@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(coord, coord), min_size=2, max_size=8), st.lists(st.tuples(coord, coord, coord, coord),
       min_size=1, max_size=4), st.floats(0.05, 1.0), st.data())
def test_the_door_rule_compiles_to_the_same_bits(path, lines, radius, data):
    path = np.array(path, dtype=float)
    lines = np.array(lines, dtype=float).reshape(-1, 2, 2)
    K = len(lines)
    closed = np.array(data.draw(st.lists(st.booleans(), min_size=K, max_size=K)))
    transit = np.array(data.draw(st.lists(st.booleans(), min_size=K, max_size=K)))
    runs = []
    for fn in (update_doors, kernels.compiled(update_doors)):
        c, t, out = closed.copy(), transit.copy(), np.zeros(K, dtype=np.int64)
        n = fn(path, len(path), lines, c, t, radius, out)
        runs.append((int(n), c.tolist(), t.tolist(), out[:n].tolist()))
    assert runs[0] == runs[1]


@st.composite
def networks(draw):
    N, L = draw(st.integers(1, 16)), draw(st.integers(1, 10))
    unit = st.floats(0.0, 1.0)
    P = np.array(draw(st.lists(unit, min_size=N * L, max_size=N * L))).reshape(N, L)
    I = np.array(draw(st.lists(unit, min_size=N * L, max_size=N * L))).reshape(N, L)
    C = np.array(draw(st.lists(st.floats(0.0, 3.0), min_size=N, max_size=N)))
    presenting = draw(st.sets(st.integers(0, L - 1), min_size=1))
    dominant = draw(st.sampled_from(sorted(presenting)))
    params = draw(st.tuples(st.floats(0.1, 200.0), st.floats(0.0, 2.0), st.floats(0.0, 0.9),
                            st.floats(0.05, 1.0), st.one_of(st.none(), st.floats(0.5, 20.0)),
                            st.sampled_from(STIMULATIONS)))
    return ac.ImmuneNetwork(P, I, C), ac.Presentation(presenting, dominant), params


@compiled
@settings(max_examples=300, deadline=None)
@given(networks())
def test_idiotypic_step_is_bit_identical(case):
    """For every reading of Eq. 8 (``stimulation``) as well."""
    net, pres, (b, k1, k2, h, total, stimulation) = case
    P, I, C = net.paratope, net.idiotope, net.concentrations
    N = P.shape[0]
    *_, (S1_fast,), (S1_slow,) = same(match, P, pres.dominant, others(pres), np.zeros(N), copy=(3,))
    assert np.array_equal(S1_fast, S1_slow)
    alpha = int(S1_fast.argmax())
    args = (P, I, C, S1_fast, alpha, b, k1, k2, h, float(N if total is None else total),
            stimulation_code(stimulation), np.zeros((4, N)))
    fast, slow, (out_fast,), (out_slow,) = same(network_step, *args, copy=(11,))
    assert fast == slow and [type(x) for x in fast] == [type(x) for x in slow]
    assert np.array_equal(out_fast, out_slow)


#: The three paths: (ARBITER_KERNELS, ARBITER_FUSED).
PATHS = {"fused": ("numba", "1"), "plugin": ("numba", "0"), "numpy": ("numpy", "0")}


def run_protocol(out: Path, path: str) -> Path:
    kernels_, fused_ = PATHS[path]
    env = {**os.environ, "ARBITER_KERNELS": kernels_, "ARBITER_FUSED": fused_, "MPLBACKEND": "Agg"}
    subprocess.run([sys.executable, "-c", "import sys; from arbiter_core.cli import main; sys.exit(main())",
                    "run", str(ROOT / "examples" / "paper.yaml"),
                    "--set", "time_limit=120", "--set", "stages.0.runs={D1: 1, D2: 1}",
                    "--set", "stages.1.runs={D1: 1, D3: 1}", "--set", "report.plots=false",
                    "--workers", "1", "--no-report", "--out", str(out)],
                   check=True, env=env, capture_output=True, cwd=ROOT)
    return out


#: Fields of runs.jsonl measured by the wall clock.
WALL_CLOCK = {"wall_time"}


def test_reduced_paper_protocol_is_identical_on_every_path(tmp_path):
    """Both stages, two runs per system, 120 s, on the fused path, the plugin path with the
    compiled kernels and the plugin path with the numpy oracles: every record field but
    wall-clock ones, and every trace array, the same bits."""
    dirs = [run_protocol(tmp_path / p, p) for p in PATHS]
    records = []
    for d in dirs:
        rows = [json.loads(line) for line in (d / "runs.jsonl").read_text().splitlines()]
        records.append(sorted(({k: v for k, v in r.items() if k not in WALL_CLOCK} for r in rows),
                              key=lambda r: r["run_id"]))
    # 11 systems (R1-R9, I_D, the HAND baseline) x 2 in M1, I_D, the best R and HAND x 2 in M2
    assert len(records[0]) == 28 and {r["stage"] for r in records[0]} == {"m1", "m2"}
    assert records[0] == records[1] == records[2]
    traces = [sorted(p.name for p in (d / "traces").glob("*.npz")) for d in dirs]
    assert traces[0] == traces[1] == traces[2] and len(traces[0]) == 28
    for name in traces[0]:
        with np.load(dirs[0] / "traces" / name) as a, np.load(dirs[1] / "traces" / name) as b, \
                np.load(dirs[2] / "traces" / name) as c:
            assert sorted(a.files) == sorted(b.files) == sorted(c.files)
            for key in a.files:
                nan = a[key].dtype.kind == "f"
                assert np.array_equal(a[key], b[key], equal_nan=nan), (name, key)
                assert np.array_equal(a[key], c[key], equal_nan=nan), (name, key)


@compiled
@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(0.0, 8.0), min_size=1, max_size=181), st.floats(0.0, 0.5), st.booleans(),
       st.integers(0, 2**32 - 1))
def test_laser_noise_is_bit_identical(ranges, sigma, on_max, seed):
    """The laser's noisy ranges: the same bits from the twin and the oracle."""
    r = np.array(ranges)
    r[::3] = 8.0                                           # rays without return
    noise = np.random.default_rng(seed).normal(0.0, sigma, len(r))
    *_, (fast,), (slow,) = same(pioneer_kernels.noisy_ranges, r, noise, 8.0, on_max, np.zeros(len(r)), copy=(4,))
    assert np.array_equal(fast, slow)


def test_an_unknown_kernels_choice_is_a_one_line_error(tmp_path):
    env = {**os.environ, "ARBITER_KERNELS": "fast"}
    proc = subprocess.run([sys.executable, "-c", "import sys; from arbiter_core.cli import main; sys.exit(main())",
                           "validate", str(ROOT / "examples" / "paper.yaml")],
                          env=env, capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "arbiter validate: error: ARBITER_KERNELS: expected one of numba, numpy, got 'fast'"


def test_the_numba_cache_lives_in_the_user_cache(monkeypatch, tmp_path):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert kernels.cache_dir() == tmp_path / "arbiter" / "numba"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert kernels.cache_dir() == Path.home() / ".cache" / "arbiter" / "numba"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert kernels.cache_dir() == tmp_path / "mine"
