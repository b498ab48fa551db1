"""The first run on a cold cache: the numpy oracles stand in while one background warm-up
compiles the fused loops, the fused path takes over once it has finished, and the episode is
the same whichever path ran."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import arbiter_core as ac
from arbiter_core import firstrun, kernels, warmup
from arbiter_core.experiments import load_builtin_paratope

pytestmark = pytest.mark.skipif(not kernels.numba_present(), reason="numba is not installed: no fused path")

P1 = load_builtin_paratope("D1")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A cache directory for the warm-up's files, a process that has settled nothing yet with
    the background warm-up asked for, and the warm-ups it would start (recorded, not run).
    numba itself keeps the suite's cache (imported with it first), so nothing compiles twice."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(kernels.cache_dir()))
    import numba  # noqa: F401
    monkeypatch.setattr(kernels, "cache_dir", lambda: tmp_path)
    monkeypatch.setenv("ARBITER_COMPILE", "background")
    monkeypatch.setattr(kernels, "FUSED", True)
    monkeypatch.setattr(kernels, "_TIER", {"oracles": False, "settled": False, "spawned": False})
    started: list = []

    def start(path, lock):
        started.append(path)
        assert firstrun.state(path) == "warming"        # the starter holds the lock it hands over
        lock.close()

    monkeypatch.setattr(firstrun, "start", start)
    yield tmp_path, started
    monkeypatch.undo()
    with kernels.running("numba"):      # leaving it makes every kernel read the switch again
        pass


def test_a_cold_cache_runs_the_oracles_and_starts_one_warm_up(cache):
    path, started = cache
    kernels.settle()
    assert kernels.oracles_standing_in() and not kernels.fused_path()
    kernels.settle()
    assert started == [path]
    with kernels.running("numba"):       # a forced path is not the warm-up's business
        assert kernels.fused_path() and not kernels.oracles_standing_in()


def test_the_fused_path_takes_over_once_the_warm_up_has_finished(cache):
    path, started = cache
    kernels.settle()
    firstrun.finish(path)
    kernels.settle()
    assert kernels.fused_path() and not kernels.oracles_standing_in()
    assert firstrun.state(path) == "ready" and started == [path]


def test_a_failed_warm_up_leaves_the_compile_to_each_process(cache):
    path, started = cache
    firstrun.finish(path, "Traceback: numba said no")
    kernels.settle()
    assert kernels.fused_path() and started == []
    assert "numba said no" in firstrun.marker(path, "failed").read_text()


def test_a_warm_up_under_way_is_waited_for_not_repeated(cache):
    path, started = cache
    with firstrun.holding(path) as held:
        assert held
        with firstrun.holding(path) as again:
            assert not again
        assert firstrun.claim(path) is None
        assert firstrun.state(path) == "warming"
        kernels.settle()
        assert kernels.oracles_standing_in() and started == []
        assert warmup.main() == 0 and firstrun.state_marked(path) is None     # a second warm-up leaves at once
    assert firstrun.state(path) == "cold"


def test_a_cache_directory_that_cannot_be_written_leaves_the_compile_to_the_process(cache, monkeypatch):
    path, started = cache
    blocked = path / "a-file"
    blocked.write_text("not a directory")
    monkeypatch.setattr(kernels, "cache_dir", lambda: blocked / "numba")
    kernels.settle()
    assert kernels.fused_path() and not kernels.oracles_standing_in() and started == []


def test_foreground_compiles_in_the_process(cache, monkeypatch):
    path, started = cache
    monkeypatch.setenv("ARBITER_COMPILE", "foreground")
    kernels.settle()
    assert kernels.fused_path() and started == []
    monkeypatch.setenv("ARBITER_COMPILE", "later")
    with pytest.raises(ac.ArbiterInputError, match="ARBITER_COMPILE: expected one of background, foreground"):
        kernels.compile_requested()


def test_an_episode_is_the_same_on_the_oracles_and_after_the_warm_up(cache):
    path, _ = cache
    options = dict(robot="pioneer3dx", time_limit=120.0, components={"laser": {"noise": 0.02}})
    kernels.settle()
    assert not kernels.fused_path()
    first = ac.run_episode("M1", "idiotypic", P1, 3, **options)
    assert warmup.main() == 0 and firstrun.state(path) == "ready"
    kernels.settle()
    assert kernels.fused_path()
    second = ac.run_episode("M1", "idiotypic", P1, 3, **options)
    for name in ("T", "stalls", "completed", "iterations", "mu_count", "stall_iterations", "stall_differences",
                 "collisions", "doors_crossed", "antibody_usage", "arbiter_statistics", "final_pose"):
        assert getattr(first, name) == getattr(second, name), name
    assert first.iterations > 100 and np.array_equal(first.final_paratope, second.final_paratope)
    assert len(first.trace) == len(second.trace) and all(x == y for x, y in zip(first.trace, second.trace))


PROBE = """
import json, sys
import arbiter_core as ac
from arbiter_core.experiments import load_builtin_paratope
r = ac.run_episode("M1", "R1", load_builtin_paratope("D1"), 1, robot="pioneer3dx", time_limit=20.0)
print(json.dumps({"numba": "numba" in sys.modules, "iterations": r.iterations}))
"""


def test_a_fresh_process_on_a_cache_being_warmed_runs_without_numba(tmp_path):
    with firstrun.holding(tmp_path) as held:        # as a warm-up under way holds it
        assert held
        env = {"NUMBA_CACHE_DIR": str(tmp_path), "ARBITER_COMPILE": "background", "ARBITER_FUSED": "1",
               "ARBITER_KERNELS": "numba", "PATH": "/usr/bin:/bin"}
        out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""                          # it started no warm-up of its own, so said nothing
    assert json.loads(out.stdout) == {"numba": False, "iterations": 40}


def test_the_warm_up_covers_every_robot_that_offers_a_fused_part(monkeypatch):
    """The warm-up's episodes: each arbiter on the Pioneer and on the TurtleBot3 (both offer a
    fused part), in the first world of the maze simulator (recorded here, not run)."""
    ran = []
    monkeypatch.setattr(warmup, "_episode", lambda world, arbiter, robot: ran.append((world, arbiter, robot)) or True)
    assert warmup.warm() == ran
    for robot in ("pioneer3dx", "turtlebot3"):
        assert {(w, a) for w, a, r in ran if r == robot} >= {("M1", "idiotypic"), ("M1", "R1"), ("M1", "table")}
