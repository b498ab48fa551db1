"""The compiled kernels against their numpy oracle: bit-identical on random inputs, and a
reduced paper protocol run under both (ARBITER_KERNELS=numba and =numpy) records the
same runs and traces."""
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
from arbiter_core.immune import idiotypic_choice, idiotypic_step, strength_of_match
from arbiter_maze import raycast, sim as maze_sim
from arbiter_maze import kernels as maze_kernels
from arbiter_maze.geometry import two_sided
from arbiter_maze.raycast import RayCaster

ROOT = Path(__file__).resolve().parents[1]
compiled = pytest.mark.skipif(not kernels.COMPILED, reason="the compiled kernels are not in use (numba missing "
                                                            "or ARBITER_KERNELS=numpy)")
coord = st.floats(-6.0, 6.0, allow_nan=False)


@st.composite
def scenes(draw):
    """Random two-sided walls, an origin, a heading and a laser or sonar fan."""
    segs = np.array(draw(st.lists(st.tuples(coord, coord, coord, coord), min_size=0, max_size=30)),
                    dtype=float).reshape(-1, 2, 2)
    ox, oy, heading = draw(coord), draw(coord), draw(st.floats(-4.0, 4.0))
    n = draw(st.sampled_from([16, 31, 181]))
    half = draw(st.floats(0.1, math.pi / 2))
    return segs, ox, oy, heading, np.linspace(-half, half, n), draw(st.floats(0.5, 10.0))


def both(module, call):
    """``call()`` with the compiled kernels, then with the numpy path of ``module``."""
    fast = call()
    with pytest.MonkeyPatch.context() as m:
        m.setattr(module, "COMPILED", False)
        slow = call()
    return fast, slow


@compiled
@settings(max_examples=80, deadline=None)
@given(scenes())
def test_scans_are_bit_identical(scene):
    segs, ox, oy, heading, bearings, R = scene
    rc = RayCaster(two_sided(segs))
    for b in (bearings, bearings[::-1]):
        fast, slow = both(raycast, lambda: rc.scan(ox, oy, heading, b, R))
        assert np.array_equal(fast, slow)
    angles = heading + bearings[::3]
    fast, slow = both(raycast, lambda: rc.cast(ox, oy, angles, R))
    assert np.array_equal(fast, slow)
    origins = (ox + 0.1 * np.cos(angles)) + 1j * (oy + 0.1 * np.sin(angles))
    fast, slow = both(raycast, lambda: rc.cast_from(origins, angles, R))
    assert np.array_equal(fast, slow)
    fast, slow = both(raycast, lambda: rc.clear(ox, oy, ox + R * math.cos(heading),
                                                             oy + R * math.sin(heading)))
    assert fast is slow or fast == slow


@compiled
@settings(max_examples=200, deadline=None)
@given(st.floats(-1e6, 1e6, allow_nan=False))
def test_wrap_is_pythons(a):
    assert maze_kernels.wrap(a) == maze_sim._wrap(a)


def drive(commands, noise):
    s = ac.get_registry().open_world("M1", time_limit=1e9, actuation_noise=noise)
    s.reset(seed=3)
    out = []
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
    fast, slow = both(maze_sim, lambda: drive(commands, noise))
    assert fast == slow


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
                            st.floats(0.05, 1.0), st.one_of(st.none(), st.floats(0.5, 20.0))))
    return ac.ImmuneNetwork(P, I, C), ac.Presentation(presenting, dominant), params


@compiled
@settings(max_examples=300, deadline=None)
@given(networks())
def test_idiotypic_step_is_bit_identical(case):
    net, pres, (b, k1, k2, h, total) = case
    fast, slow = both(kernels,
                      lambda: idiotypic_step(net, pres, b, k1, k2, h=h, total=total))
    for name, x, y in zip(fast._fields, fast, slow):
        assert np.array_equal(x, y), name
        assert type(x) is type(y) or isinstance(x, np.ndarray), name
    fast, slow = both(kernels, lambda: strength_of_match(net.paratope, pres))
    assert np.array_equal(fast, slow)
    fast, slow = both(kernels, lambda: idiotypic_choice(net, pres, b, k1, k2, h=h, total=total))
    assert fast[:2] == slow[:2] and fast.memory == slow.memory
    assert np.array_equal(fast.concentrations, slow.concentrations)


def run_protocol(out: Path, choice: str) -> Path:
    env = {**os.environ, "ARBITER_KERNELS": choice, "MPLBACKEND": "Agg"}
    subprocess.run([sys.executable, "-c", "import sys; from arbiter_core.cli import main; sys.exit(main())",
                    "run", str(ROOT / "examples" / "paper.yaml"),
                    "--set", "time_limit=120", "--set", "stages.0.runs={D1: 1, D2: 1}",
                    "--set", "stages.1.runs={D1: 1, D3: 1}", "--set", "report.plots=false",
                    "--workers", "1", "--no-report", "--out", str(out)],
                   check=True, env=env, capture_output=True, cwd=ROOT)
    return out


#: Fields of runs.jsonl measured by the wall clock.
WALL_CLOCK = {"wall_time"}


def test_reduced_paper_protocol_is_identical_under_both_kernels(tmp_path):
    """Both stages, two runs per system, 120 s: every record field but wall-clock ones, and
    every trace array, the same bits whichever kernels ran."""
    dirs = [run_protocol(tmp_path / k, k) for k in kernels.CHOICES]
    records = []
    for d in dirs:
        rows = [json.loads(line) for line in (d / "runs.jsonl").read_text().splitlines()]
        records.append(sorted(({k: v for k, v in r.items() if k not in WALL_CLOCK} for r in rows),
                              key=lambda r: r["run_id"]))
    # 11 systems (R1-R9, I_D, the HAND baseline) x 2 in M1, I_D, the best R and HAND x 2 in M2
    assert len(records[0]) == 28 and {r["stage"] for r in records[0]} == {"m1", "m2"}
    assert records[0] == records[1]
    traces = [sorted(p.name for p in (d / "traces").glob("*.npz")) for d in dirs]
    assert traces[0] == traces[1] and len(traces[0]) == 28
    for name in traces[0]:
        with np.load(dirs[0] / "traces" / name) as a, np.load(dirs[1] / "traces" / name) as b:
            assert sorted(a.files) == sorted(b.files)
            for key in a.files:
                assert np.array_equal(a[key], b[key], equal_nan=a[key].dtype.kind == "f"), (name, key)


@compiled
@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(0.0, 8.0), min_size=1, max_size=181), st.floats(0.0, 0.5), st.booleans(),
       st.integers(0, 2**32 - 1))
def test_laser_noise_is_bit_identical(ranges, sigma, on_max, seed):
    """The laser's noisy ranges: the same bits with and without the compiled kernel."""
    from arbiter_pioneer import laser as laser_module
    r = np.array(ranges)
    r[::3] = 8.0                                           # rays without return

    class Still:
        pose, doors_crossed = (0.0, 0.0, 0.0), 0

        def range_scan(self, bearings, max_range, *, offset=(0.0, 0.0)):
            return r

    def read():
        sensor = laser_module.LaserSensor(samples=len(r), noise=sigma, noise_on_max=on_max)
        sensor.reset(np.random.default_rng(seed))
        return sensor.read(Still()).ranges

    fast, slow = both(laser_module, read)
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
