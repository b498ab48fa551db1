"""Hypothesis properties of the idiotypic step and of Eq. 14 over random P, I, C and presentations."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import arbiter_core as ac
from arbiter_core.immune import idiotypic_step, strength_of_match
from arbiter_core.testing import networks, paratopes, presentations, scenarios
from arbiter_idiotypic import IdiotypicArbiter

FAST = settings(max_examples=80, deadline=None)

params = st.fixed_dictionaries({
    "b": st.one_of(st.sampled_from([80.0, 1.0, 0.001]), st.floats(1e-3, 200.0)),
    "k1": st.one_of(st.sampled_from([0.0, 0.65, 2.0]), st.floats(0.0, 5.0)),
    "k2": st.one_of(st.sampled_from([0.0, 0.05, 0.999]), st.floats(0.0, 1.0, exclude_max=True)),
})


@FAST
@given(scenarios(), params)
def test_concentrations_finite_nonnegative_and_sum_to_n(scenario, p):
    net, steps, seed = scenario
    N = net.n_antibodies
    arb = IdiotypicArbiter(**p)
    rng = np.random.default_rng(seed)
    for pres, tau in steps:
        sel = arb.select(net, pres, rng)
        C = net.concentrations
        assert C.shape == (N,)
        assert np.all(np.isfinite(C)) and np.all(C >= 0), C
        assert math.isclose(C.sum(), N, rel_tol=1e-12), C.sum()
        Cn = net.normalized_concentrations
        assert math.isclose(Cn.sum(), 1.0, rel_tol=1e-12)
        assert np.all(Cn >= 0)
        assert sel.chosen == int(np.flatnonzero(C == C.max())[0])  # beta: argmax, lowest index on ties
        ac.reinforce(net, sel, pres.dominant, tau)


@FAST
@given(scenarios(), params)
def test_alpha_is_the_lowest_argmax_of_s1(scenario, p):
    net, steps, seed = scenario
    arb = IdiotypicArbiter(**p)
    rng = np.random.default_rng(seed)
    for pres, tau in steps:
        S1 = strength_of_match(net.paratope, pres)
        sel = arb.select(net, pres, rng)
        assert S1[sel.alpha] == S1.max()
        assert sel.alpha == int(np.flatnonzero(S1 == S1.max())[0])
        ac.reinforce(net, sel, pres.dominant, tau)


@st.composite
def uniform_start(draw):
    """A network whose concentrations are all equal (the start of an episode, or any c >= 0)."""
    net = draw(networks())
    c = draw(st.one_of(st.just(1.0), st.just(0.0), st.floats(1e-6, 10.0)))
    net.concentrations = np.full(net.n_antibodies, c)
    return net, draw(presentations(net.n_antigens))


@FAST
@given(uniform_start(), params)
def test_without_suppression_and_idiotope_beta_is_alpha(case, p):
    # k1 = 0 and I = 0 make S2 = S3 = 0, so Sg = S1 and C' = (1 - k2) c + b S1 from equal
    # concentrations: an increasing function of S1, hence beta = alpha (lowest index on ties).
    net, pres = case
    net.idiotope = np.zeros_like(net.paratope)
    arb = IdiotypicArbiter(b=p["b"], k1=0.0, k2=p["k2"])
    S1 = strength_of_match(net.paratope, pres)
    sel = arb.select(net, pres, np.random.default_rng(0))
    C = net.concentrations
    if sel.chosen != sel.alpha:
        # only rounding may merge two slightly different S1 values into one concentration (e.g.
        # c = 1, b * S1 = 1e-300), and then the lower index wins the tie
        assert C[sel.chosen] == C[sel.alpha] and sel.chosen < sel.alpha
        assert S1[sel.chosen] < S1[sel.alpha]
    assert sel.alpha == int(np.flatnonzero(S1 == S1.max())[0])


@FAST
@given(uniform_start(), params)
def test_without_suppression_and_idiotope_the_step_has_no_network_terms(case, p):
    net, pres = case
    net.idiotope = np.zeros_like(net.paratope)
    step = idiotypic_step(net, pres, p["b"], 0.0, p["k2"])
    assert np.all(step.S2 == 0) and np.all(step.S3 == 0)
    assert np.array_equal(step.Sg, step.S1)


@st.composite
def reinforcements(draw):
    p_max = draw(st.one_of(st.just(1.0), st.floats(0.01, 1.0)))
    n, l = draw(st.integers(1, 16)), draw(st.integers(1, 8))
    net = ac.ImmuneNetwork(draw(paratopes(n, l, p_max=p_max)), np.zeros((n, l)), p_max=p_max)
    tau_values = st.one_of(st.sampled_from([0.1, -0.1, 1e300, -1e300, 0.0]),
                           st.floats(allow_nan=False, allow_infinity=False))
    script = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, l - 1), tau_values),
                           min_size=1, max_size=20))
    return net, p_max, script


@FAST
@given(reinforcements())
def test_paratope_stays_in_range_after_any_tau(case):
    net, p_max, script = case
    for chosen, d, tau in script:
        before = net.paratope.copy()
        value = ac.reinforce(net, chosen, dominant=d, tau=tau, p_max=p_max)
        assert 0.0 <= value <= p_max
        assert net.paratope[chosen, d] == value == min(p_max, max(0.0, before[chosen, d] + tau))
        assert net.last_tau == tau
        mask = np.ones_like(before, dtype=bool)
        mask[chosen, d] = False
        assert np.array_equal(net.paratope[mask], before[mask])  # only P[chosen, d] moves
        assert np.all(net.paratope >= 0) and np.all(net.paratope <= p_max)


@FAST
@given(scenarios(), params, st.integers(0, 2 ** 32 - 1))
def test_the_step_is_deterministic(scenario, p, other_seed):
    net, steps, seed = scenario
    a, b = net.copy(), net.copy()
    arb_a, arb_b = IdiotypicArbiter(**p), IdiotypicArbiter(**p)
    rng_a, rng_b = np.random.default_rng(seed), np.random.default_rng(other_seed)
    for pres, tau in steps:
        before = a.copy()
        s1 = idiotypic_step(a, pres, **p)
        s2 = idiotypic_step(a, pres, **p)
        for field in ("S1", "H", "S2", "S3", "Sg", "concentrations"):
            assert np.array_equal(getattr(s1, field), getattr(s2, field))
        assert (s1.alpha, s1.beta) == (s2.alpha, s2.beta)
        # idiotypic_step does not touch the network
        assert np.array_equal(a.concentrations, before.concentrations)
        assert np.array_equal(a.paratope, before.paratope)
        # select does not depend on the generator it is given
        sa, sb = arb_a.select(a, pres, rng_a), arb_b.select(b, pres, rng_b)
        assert (sa.alpha, sa.chosen) == (sb.alpha, sb.chosen) == (s1.alpha, s1.beta)
        assert np.array_equal(a.concentrations, b.concentrations)
        assert np.array_equal(a.concentrations, s1.concentrations)
        ac.reinforce(a, sa, pres.dominant, tau)
        ac.reinforce(b, sb, pres.dominant, tau)
    assert np.array_equal(a.paratope, b.paratope)


@FAST
@given(scenarios(), params)
def test_select_never_changes_the_paratope_or_idiotope(scenario, p):
    net, steps, seed = scenario
    arb = IdiotypicArbiter(**p)
    for pres, _tau in steps:
        P, I = net.paratope.copy(), net.idiotope.copy()
        arb.select(net, pres, np.random.default_rng(seed))
        assert np.array_equal(net.paratope, P) and np.array_equal(net.idiotope, I)
