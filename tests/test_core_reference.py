"""An independent implementation of the idiotypic step (Eqs. 3 and 6-13) in six steps, in plain Python loops,
compared against IdiotypicArbiter.select on random inputs.

It deliberately shares nothing with arbiter_core.immune: lists, not arrays; loops,
not matrix products.
"""
from __future__ import annotations

import math
import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import arbiter_core as ac
from arbiter_core.testing import scenarios
from arbiter_idiotypic import IdiotypicArbiter

REL = 1e-9


def reference_step(P, I, C, presenting, dominant, b, k1, k2, stimulation="complement"):
    """Steps 1-6 (G; S1 and alpha; H; S2, S3 and Sg; C; beta) to the letter; returns
    (S1, alpha, H, S2, S3, Sg, C_next, beta). ``stimulation``: Eq. 8 as printed
    (``complement``, 1 - P) or with the paratope itself (``paratope``)."""
    N, L = len(P), len(P[0])
    # 1. G: dominant column 2 where P > 0 else 0; other presenting 0.25; the rest 0
    G = [[0.0] * L for _ in range(N)]
    for i in range(N):
        for j in range(L):
            if j == dominant:
                G[i][j] = 2.0 if P[i][j] > 0 else 0.0
            elif j in presenting:
                G[i][j] = 0.25
    # 2. S1 and alpha (lowest index on ties)
    S1 = [0.0] * N
    for i in range(N):
        for j in range(L):
            S1[i] += P[i][j] * G[i][j]
    alpha = 0
    for i in range(1, N):
        if S1[i] > S1[alpha]:
            alpha = i
    # 3. competing antibodies
    H = [1.0 if (i != alpha and S1[i] > 0) else 0.0 for i in range(N)]
    # 4. S2, S3 with the concentrations from before the update
    S2, S3 = [0.0] * N, [0.0] * N
    for i in range(N):
        for m in range(L):
            S2[i] += P[alpha][m] * I[i][m] * H[i] * C[i] * C[alpha]
            q = P[i][m] if stimulation == "paratope" else 1.0 - P[i][m]
            S3[i] += q * I[alpha][m] * H[i] * C[i] * C[alpha]
    Sg = [S1[i] - k1 * S2[i] + S3[i] for i in range(N)]
    # 5. Eq. 11, clamp, rescale to N (all zero: reset to ones)
    Cn = [C[i] + b * Sg[i] - k2 * C[i] for i in range(N)]
    Cn = [c if c > 0 else 0.0 for c in Cn]
    total = sum(Cn)
    Cn = [c * N / total for c in Cn] if total > 0 else [1.0] * N
    # 6. beta (lowest index on ties)
    beta = 0
    for i in range(1, N):
        if Cn[i] > Cn[beta]:
            beta = i
    return S1, alpha, H, S2, S3, Sg, Cn, beta


def reference_reinforce(P, chosen, d, tau, p_max=1.0):
    P[chosen][d] = min(p_max, max(0.0, P[chosen][d] + tau))


def near_tie(values, i, j):
    """True if i and j are within rounding of each other (then either may win)."""
    scale = max(1.0, max(abs(v) for v in values))
    return abs(values[i] - values[j]) <= 1e-9 * scale


params = st.fixed_dictionaries({
    "b": st.one_of(st.just(80.0), st.floats(1e-3, 200.0)),
    "k1": st.one_of(st.just(0.65), st.floats(0.0, 3.0)),
    "k2": st.one_of(st.just(0.05), st.floats(0.0, 0.99)),
    "stimulation": st.sampled_from(["complement", "paratope"]),
})


def compare(net, steps, p):
    """Run both on the same inputs; True if every step agreed (stops at a rounding tie)."""
    P = net.paratope.tolist()
    I = net.idiotope.tolist()
    C = net.concentrations.tolist()
    arb = IdiotypicArbiter(**p)
    rng = np.random.default_rng(0)
    for pres, tau in steps:
        S1, alpha, H, S2, S3, Sg, Cn, beta = reference_step(P, I, C, set(pres.presenting), pres.dominant, **p)
        sel = arb.select(net, pres, rng)
        if sel.alpha != alpha:
            assert near_tie(S1, sel.alpha, alpha), (sel.alpha, alpha, S1)
            return False
        np.testing.assert_allclose(net.concentrations, Cn, rtol=REL, atol=1e-12)
        if sel.chosen != beta:
            assert near_tie(Cn, sel.chosen, beta), (sel.chosen, beta, Cn)
            return False
        C = Cn
        reference_reinforce(P, beta, pres.dominant, tau)
        ac.reinforce(net, sel, pres.dominant, tau)
        assert net.paratope.tolist() == P
    return True


@settings(max_examples=120, deadline=None)
@given(scenarios(max_steps=8), params)
def test_select_matches_the_reference_on_random_inputs(scenario, p):
    net, steps, _seed = scenario
    compare(net, steps, p)


def test_select_matches_the_reference_in_long_table3_episodes():
    """16 x 8 with Table 3's idiotope, paratopes in [0.5, 0.75] as D1-D3, the paper's
    parameters, 300 iterations of presentations by Table 1's priorities."""
    priorities = (2, 2, 2, 0, 3, 4, 5, 1)
    agreed = 0
    for seed in range(5):
        r = random.Random(seed)
        P = [[r.uniform(0.5, 0.75) for _ in range(8)] for _ in range(16)]
        net = ac.ImmuneNetwork(P, ac.TABLE3_IDIOTOPE)
        steps = []
        for _ in range(300):
            pres = r.sample(range(8), r.randint(1, 4))
            steps.append((ac.Presentation.by_priority(pres, priorities), r.choice([0.1, -0.1, -0.2])))
        agreed += compare(net, steps, {"b": 80.0, "k1": 0.65, "k2": 0.05})
    assert agreed >= 4  # a rounding tie may cut one episode short, not most of them


def test_reference_has_idiotypic_differences():
    """Guard against a vacuous comparison: on the paper's setting beta != alpha does happen."""
    r = random.Random(1)
    P = [[r.uniform(0.5, 0.75) for _ in range(8)] for _ in range(16)]
    I = ac.TABLE3_IDIOTOPE.tolist()
    C = [1.0] * 16
    diffs = 0
    for _ in range(200):
        pres = ac.Presentation.by_priority(r.sample(range(8), r.randint(1, 3)), (2, 2, 2, 0, 3, 4, 5, 1))
        _S1, alpha, *_rest, C, beta = reference_step(P, I, C, set(pres.presenting), pres.dominant, 80.0, 0.65, 0.05)
        diffs += alpha != beta
        reference_reinforce(P, beta, pres.dominant, r.choice([0.1, -0.1]))
    assert diffs > 0


@pytest.mark.parametrize("N,L", [(1, 1), (1, 8), (16, 1), (3, 2)])
def test_degenerate_sizes_match(N, L):
    r = random.Random(N * 100 + L)
    for _ in range(50):
        P = [[r.choice([0.0, 0.5, 1.0, r.random()]) for _ in range(L)] for _ in range(N)]
        I = [[r.choice([0.0, 0.5, 1.0]) for _ in range(L)] for _ in range(N)]
        C = [r.choice([0.0, 1.0, r.uniform(0, 3)]) for _ in range(N)]
        net = ac.ImmuneNetwork(P, I, C)
        pres = r.sample(range(L), r.randint(1, L))
        compare(net, [(ac.Presentation(pres, r.choice(pres)), 0.1)], {"b": 80.0, "k1": 0.65, "k2": 0.05})
    assert math.isfinite(sum(net.concentrations))
