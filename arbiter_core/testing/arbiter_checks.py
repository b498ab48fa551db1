"""check_arbiter: an arbiter's contract on random networks and presentations."""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..episode import check_statistics
from ..errors import ArbiterInputError
from ..immune import reinforce, strength_of_match
from ..interfaces import Arbiter
from ..network import ImmuneNetwork, Presentation, Selection
from ..validation import check_flag
from .support import call_checked, resolve_component
from .hypothesis_support import need_hypothesis, check_settings, assume, given
from .strategies import scenarios
from .values import is_int


def _check_concentrations(label: str, network: ImmuneNetwork, when: str) -> None:
    C = network.concentrations
    N = network.n_antibodies
    assert isinstance(C, np.ndarray) and C.shape == (N,), (
        f"{label}: {when}, concentrations must be a numpy vector of length N={N}, got "
        f"{type(C).__name__} {getattr(C, 'shape', '')}")
    assert np.all(np.isfinite(C)), f"{label}: {when}, concentrations are not finite: {C}"
    assert np.all(C >= 0), f"{label}: {when}, concentrations are negative: {C}"


def _run_arbiter(arb: Arbiter, label: str, network: ImmuneNetwork,
                 steps: Sequence[tuple[Presentation, float]], seed: int) -> list[tuple[int, int, tuple]]:
    """Reset ``arb`` on ``network`` and run ``steps``, checking each selection; the choices."""
    rng = np.random.default_rng(seed)
    try:
        arb.reset(network, rng)
    except AssertionError:
        raise
    except ArbiterInputError:
        # an arbiter may refuse a network it cannot work with (e.g. too few antibodies for
        # its alternatives), with a clear error at reset: this example does not apply
        assume(False)
    except Exception as exc:  # noqa: BLE001
        raise AssertionError(f"{label}: reset() raised {type(exc).__name__}: {exc}") from exc
    _check_concentrations(label, network, "after reset()")
    N = network.n_antibodies
    out = []
    for k, (pres, tau) in enumerate(steps):
        P_before = network.paratope.copy()
        I_before = network.idiotope.copy()
        S1 = strength_of_match(P_before, pres)
        sel = call_checked(label, f"select() at step {k} ({pres})", arb.select, network, pres, rng)
        where = f"step {k} ({pres})"
        assert isinstance(sel, Selection), f"{label}: {where}: select returned {type(sel).__name__}, expected a Selection"
        for field in ("alpha", "chosen"):
            value = getattr(sel, field)
            assert is_int(value), (
                f"{label}: {where}: Selection.{field} must be a Python int, got {type(value).__name__} "
                f"{value!r} (wrap it in int())")
            assert 0 <= value < N, f"{label}: {where}: Selection.{field}={value} is out of range 0..{N - 1}"
        top = float(S1.max())
        assert S1[sel.alpha] >= top - 1e-12 * max(1.0, abs(top)), (
            f"{label}: {where}: alpha={sel.alpha} is not an argmax of S1: S1[alpha]={S1[sel.alpha]!r}, "
            f"max S1={top!r} at {int(np.argmax(S1))}; S1={S1.tolist()}")
        assert network.paratope.shape == P_before.shape and np.array_equal(network.paratope, P_before), (
            f"{label}: {where}: select modified the paratope (only the reinforcer may change P)")
        assert network.idiotope.shape == I_before.shape and np.array_equal(network.idiotope, I_before), (
            f"{label}: {where}: select modified the idiotope")
        _check_concentrations(label, network, f"after select at {where}")
        out.append((sel.alpha, sel.chosen, tuple(network.concentrations.tolist())))
        reinforce(network, sel, pres.dominant, tau)
    stats = call_checked(label, "statistics()", arb.statistics)
    try:
        check_statistics(arb.name, stats)
    except ArbiterInputError as exc:
        raise AssertionError(str(exc)) from None
    return out


def check_arbiter(arbiter: str | type[Arbiter] | Arbiter, *, registry=None,
                  params: Mapping[str, Any] | None = None, n: int | None = None, l: int | None = None,
                  max_examples: int = 50, settings=None) -> None:
    """Check an arbiter's contract (see the package docstring); raise AssertionError on a violation."""
    need_hypothesis()
    arb, factory, label = resolve_component("arbiter", arbiter, Arbiter, registry, params)
    try:
        check_flag(f"{label}: uses_concentrations", type(arb).uses_concentrations)
    except ArbiterInputError as exc:
        raise AssertionError(str(exc)) from None

    @check_settings(max_examples, settings)
    @given(scenarios(n, l))
    def prop(scenario):
        net, steps, seed = scenario
        first = _run_arbiter(arb, label, net.copy(), steps, seed)
        again = _run_arbiter(arb, label, net.copy(), steps, seed)
        assert again == first, (
            f"{label}: not deterministic after reset(): the same network, presentations and seed gave "
            f"choices {[(a, c) for a, c, _ in first]} then {[(a, c) for a, c, _ in again]} "
            f"(or different concentrations)")
        if factory is not None:
            fresh = _run_arbiter(factory(), label, net.copy(), steps, seed)
            assert fresh == first, (
                f"{label}: a fresh instance chose {[(a, c) for a, c, _ in fresh]} but a reset one chose "
                f"{[(a, c) for a, c, _ in first]}: reset() does not forget some state")

    prop()
