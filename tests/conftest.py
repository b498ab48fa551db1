"""Every test runs with the built-in plugins loaded: a built-in plugin that fails to load
(an ImportError in ``sims/arbiter_maze/plugin.py``, say) fails the whole suite at once,
instead of being skipped by the registry and hiding behind skipped tests."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

# The suite compiles where a kernel is first needed (as CI's cold cache did before the
# background warm-up existed): no test process starts a warm-up behind the tests' backs (a
# whole-suite session starts one of its own, below). tests/test_fused_firstrun.py tests the
# warm-up itself.
os.environ["ARBITER_COMPILE"] = "foreground"

#: Every component the project's own plugins register, by kind.
BUILT_IN = {
    "arbiter": {"idiotypic", "probabilistic", "rl-only", "memory", *(f"R{i}" for i in range(1, 10))},
    "robot": {"pioneer3dx"},
    "sensor": {"laser", "sonar", "camera", "odometry"},
    "detector": {"pioneer-antigens"},
    "reinforcer": {"pioneer-rl"},
    "world": {"M1", "M2"},
    "world_format": {".yaml", ".yml", ".world"},
    "executor": {"local", "dask"},
}


def built_in_problems() -> list[str]:
    """What is wrong with the built-in plugins in this environment (nothing, normally)."""
    from arbiter_core.registry import DISTRIBUTION, get_registry
    reg = get_registry()
    problems = [str(f) for f in reg.failures if f.dist == DISTRIBUTION]
    for kind, names in BUILT_IN.items():
        missing = names - set(reg.names(kind))
        if missing:
            problems.append(f"{kind} {', '.join(sorted(missing))} not registered")
    return problems


def pytest_sessionstart(session: pytest.Session) -> None:
    problems = built_in_problems()
    if problems:
        pytest.exit("the built-in plugins did not load: " + "; ".join(problems), returncode=3)


#: A session of at least this many tests (the whole suite) compiles the common fused loops in
#: one background warm-up, on the second core, while the first tests run.
WARM_UP_FROM = 500
#: Where the session keeps its warm-up process.
WARM_UP: pytest.StashKey = pytest.StashKey()


def pytest_collection_finish(session: pytest.Session) -> None:
    """On a cold numba cache the suite spends minutes compiling the fused loops, one after
    another in the test process. A whole-suite session starts the warm-up
    (``python -m arbiter_core.warmup``: the default loops of every robot and arbiter kind) beside
    it, so that the tests that need a loop later load it from the cache instead; a test that
    needs one sooner compiles it as before. The results do not depend on it."""
    from arbiter_core import kernels
    if len(session.items) < WARM_UP_FROM or not kernels.COMPILED or not kernels.FUSED:
        return
    session.config.stash[WARM_UP] = subprocess.Popen(
        [sys.executable, "-m", "arbiter_core.warmup"], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, env={**os.environ, "NUMBA_CACHE_DIR": str(kernels.cache_dir())})


def pytest_sessionfinish(session: pytest.Session) -> None:
    """The warm-up does not outlive the session."""
    proc = session.config.stash.get(WARM_UP, None)
    if proc is not None and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--fuzz", action="store", nargs="?", type=int, const=12_000, default=0, metavar="N",
                     help="tests/test_fuzz_inputs.py: try N inputs (default 12000) instead of the suite's budget")
