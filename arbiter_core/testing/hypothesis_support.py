"""The optional hypothesis import and the settings every check runs under.

hypothesis is a test dependency: without it the strategies and checks raise
ImportError when used, while FakeWorld and ScriptedReinforcer keep working.
"""
from __future__ import annotations

try:  # hypothesis is a test dependency; FakeWorld and ScriptedReinforcer work without it
    from hypothesis import HealthCheck, assume, given, settings
    from hypothesis import strategies as st
except ImportError:  # pragma: no cover
    st = None  # type: ignore[assignment]
    HealthCheck = assume = given = settings = None  # type: ignore[assignment]


def need_hypothesis() -> None:
    if st is None:  # pragma: no cover
        raise ImportError("arbiter_core.testing needs hypothesis: pip install 'idiotypic-arbiter[test]'")


def check_settings(max_examples: int, parent=None):
    # ``parent`` (hypothesis settings, e.g. a profile) supplies everything not fixed here
    return settings(parent, max_examples=max_examples, deadline=None, database=None,
                    suppress_health_check=list(HealthCheck), report_multiple_bugs=False)
