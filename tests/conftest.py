"""Every test runs with the built-in plugins loaded: a built-in plugin that fails to load
(an ImportError in ``sims/arbiter_maze/plugin.py``, say) fails the whole suite at once,
instead of being skipped by the registry and hiding behind skipped tests."""
from __future__ import annotations

import os

import pytest

# The suite compiles where a kernel is first needed (as CI's cold cache did before the
# background warm-up existed): no test process starts a warm-up behind the tests' backs.
# tests/test_fused_firstrun.py tests the warm-up itself.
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


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--fuzz", action="store", nargs="?", type=int, const=12_000, default=0, metavar="N",
                     help="tests/test_fuzz_inputs.py: try N inputs (default 12000) instead of the suite's budget")
