"""The memory arbiter (the paper's future work): conformance, seeded frequencies within binomial bounds,
each feature's effect, all features off = a plain alpha selector, bad parameters."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import arbiter_core as ac
from arbiter_core import ImmuneNetwork, Presentation, TABLE3_IDIOTOPE
from arbiter_core.immune import ranked, strength_of_match
from arbiter_core.testing import check_arbiter, scenarios
from arbiter_memory import MemoryArbiter
from arbiter_memory.arbiter import MU_FREE, MU_STALL

OFF = {"memory": False, "weighted": False, "rates": False, "similar": 0.0}
ABLATIONS = [{"memory": False}, {"weighted": False}, {"rates": False, "mu": 0.06}, {"similar": 0.0}, OFF]

STALL = Presentation({5, 2}, dominant=5)
FREE = Presentation({3, 7}, dominant=7)


def within_binomial(k: int, n: int, p: float, sigmas: float = 4.5) -> bool:
    return abs(k - n * p) <= sigmas * math.sqrt(n * p * (1 - p)) + 1


def paper_network(seed: int = 0) -> ImmuneNetwork:
    P = np.random.default_rng(seed).uniform(0.5, 0.75, (16, 8))
    return ImmuneNetwork(P, TABLE3_IDIOTOPE)


def test_registered_through_the_entry_points():
    assert "memory" in ac.get_registry().names("arbiter")
    arb = ac.create_arbiter("memory", mu_stall=0.5)
    assert isinstance(arb, MemoryArbiter) and arb.mu_stall == 0.5


@pytest.mark.parametrize("params", [{}] + ABLATIONS + [{"recency": "avoid", "similarity": "paratope"}])
def test_conforms_with_every_ablation(params):
    check_arbiter("memory", params=params, max_examples=15)


@settings(max_examples=40, deadline=None)
@given(scenarios())
def test_all_features_off_is_a_plain_alpha_selector(scenario):
    net, steps, seed = scenario
    arb = MemoryArbiter(**OFF)
    rng = np.random.default_rng(seed)
    arb.reset(net, rng)
    for pres, tau in steps:
        sel = arb.select(net, pres, rng)
        alpha = int(ranked(strength_of_match(net.paratope, pres))[0])
        assert sel.alpha == sel.chosen == alpha
        ac.reinforce(net, sel, pres.dominant, tau)


@pytest.mark.parametrize("pres, rate", [(STALL, MU_STALL), (FREE, MU_FREE)])
def test_seeded_alternative_rates_match_mu_stall_and_mu_free(pres, rate):
    net = paper_network()
    arb = MemoryArbiter()
    rng = np.random.default_rng(11)
    arb.reset(net, rng)
    n = 4000
    k = sum(arb.select(net, pres, rng).differs for _ in range(n))
    assert within_binomial(k, n, rate), (k, n * rate)


def test_rates_off_uses_the_single_rate_mu_in_stalls_and_free():
    net = paper_network()
    arb = MemoryArbiter(rates=False, mu=0.3)
    rng = np.random.default_rng(5)
    arb.reset(net, rng)
    for pres in (STALL, FREE):
        k = sum(arb.select(net, pres, rng).differs for _ in range(3000))
        assert within_binomial(k, 3000, 0.3)


def test_seeded_alternatives_follow_the_stated_probabilities():
    net = paper_network(3)
    arb = MemoryArbiter(memory=False, mu_free=1.0, mu_stall=1.0, temperature=0.7)
    rng = np.random.default_rng(2)
    arb.reset(net, rng)
    S1 = strength_of_match(net.paratope, FREE)
    alpha = int(ranked(S1)[0])
    p = arb.alternative_probabilities(net, S1, alpha)
    assert p[alpha] == 0 and p.sum() == pytest.approx(1.0)
    n = 6000
    counts = np.bincount([arb.select(net, FREE, rng).chosen for _ in range(n)], minlength=16)
    assert counts[alpha] == 0
    for i in range(16):
        assert within_binomial(int(counts[i]), n, float(p[i])), (i, counts[i], n * p[i])


def test_weighted_off_and_similar_off_draws_uniformly():
    net = paper_network()
    arb = MemoryArbiter(weighted=False, similar=0.0)
    S1 = strength_of_match(net.paratope, FREE)
    alpha = int(ranked(S1)[0])
    arb.reset(net, np.random.default_rng(0))
    p = arb.alternative_probabilities(net, S1, alpha)
    assert np.allclose(np.delete(p, alpha), 1 / 15)


@given(st.integers(0, 15))
def test_weighted_choice_prefers_a_better_match(alpha):
    P = np.full((16, 8), 0.5)
    P[alpha, 7] = 1.0
    P[(alpha + 1) % 16, 7] = 0.9                   # second best
    net = ImmuneNetwork(P, TABLE3_IDIOTOPE)
    arb = MemoryArbiter(memory=False, similar=0.0)
    arb.reset(net, np.random.default_rng(0))
    S1 = strength_of_match(P, FREE)
    p = arb.alternative_probabilities(net, S1, alpha)
    second = (alpha + 1) % 16
    assert all(p[second] > p[i] for i in range(16) if i not in (alpha, second))


def test_memory_sign_prefers_or_avoids_recently_used_antibodies():
    net = ImmuneNetwork(np.full((16, 8), 0.5), TABLE3_IDIOTOPE)
    S1 = strength_of_match(net.paratope, FREE)       # all equal: alpha is 0
    probs = {}
    for recency in ("prefer", "avoid"):
        arb = MemoryArbiter(recency=recency, similar=0.0, w=0.0)
        arb.reset(net, np.random.default_rng(0))
        arb.m[4] = 3.0                                # antibody 4 ran recently
        probs[recency] = arb.alternative_probabilities(net, S1, 0)
    assert probs["prefer"][4] > probs["prefer"][5] and probs["avoid"][4] < probs["avoid"][5]


def test_use_memory_decays_and_rises_with_use():
    net = paper_network()
    arb = MemoryArbiter(decay=0.25, rates=False, mu=0.0)
    rng = np.random.default_rng(0)
    arb.reset(net, rng)
    alpha = arb.select(net, FREE, rng).chosen
    arb.select(net, FREE, rng)
    assert arb.m[alpha] == pytest.approx(1.75) and np.count_nonzero(arb.m) == 1


def test_similarity_prefers_alternatives_with_close_idiotope_rows():
    net = ImmuneNetwork(np.full((16, 8), 0.5), TABLE3_IDIOTOPE)
    arb = MemoryArbiter(weighted=False, similar=2.0)
    S1 = strength_of_match(net.paratope, FREE)
    arb.reset(net, np.random.default_rng(0))
    p = arb.alternative_probabilities(net, S1, 0)    # alpha 0: Table 3 row 0 equals rows 10, 14, 15
    d = np.linalg.norm(TABLE3_IDIOTOPE - TABLE3_IDIOTOPE[0], axis=1)
    closest = [i for i in range(1, 16) if d[i] == 0]
    assert closest == [10, 14, 15]
    assert all(p[c] > p[i] for c in closest for i in range(1, 16) if d[i] > 0)


@pytest.mark.parametrize("params, message", [
    ({"memory": "yes"}, "memory: expected true or false"),
    ({"mu_stall": 1.5}, "mu_stall: expected a number <= 1"),
    ({"temperature": 0}, "temperature: expected a number > 0"),
    ({"recency": "sometimes"}, "recency: expected one of prefer, avoid"),
    ({"similarity": "action"}, "similarity: expected one of idiotope, paratope"),
    ({"stall_antigens": [5, -1]}, r"stall_antigens\[1\]: expected an antigen index"),
    ({"similar": -1}, "similar: expected a number >= 0"),
])
def test_bad_parameters_name_the_parameter(params, message):
    with pytest.raises(ac.ArbiterInputError, match=message):
        MemoryArbiter(**params)


def test_analyze_fits_the_arbiters_own_choice_rule():
    """One home for the choice rule: the memory arbiter carries it, analyze's fit takes it
    from the arbiter's class, and the arbiter's draws follow the same functions."""
    import arbiter_memory
    from arbiter_core.results.analysis import choice_fit

    memory = ac.get_registry().get("arbiter", "memory")
    assert memory is arbiter_memory.MemoryArbiter
    rule = memory.choice_logits
    assert rule is arbiter_memory.arbiter.choice_logits
    rng = np.random.default_rng(3)
    net = ac.ImmuneNetwork(rng.uniform(0.5, 0.75, (16, 8)))
    arb = ac.create_arbiter("memory", w=0.7, temperature=0.5, similar=0.5)
    arb.reset(net, rng)
    arb.m[:] = rng.uniform(0, 3, 16)
    pres = ac.Presentation({3, 7}, 7)
    S1 = ac.strength_of_match(net.paratope, pres)
    alpha = int(np.argmax(S1))
    others = np.delete(np.arange(16), alpha)
    zS, zM, d = memory.choice_features(S1, arb.m, net.idiotope, alpha)
    assert np.array_equal(d, np.linalg.norm(net.idiotope[others] - net.idiotope[alpha], axis=1))
    logit = rule(zS, zM, d, d.mean(), w=0.7, temperature=0.5, recency_sign=1.0, similar=0.5)
    p = np.exp(logit - logit.max())
    assert np.allclose(arb.alternative_probabilities(net, S1, alpha)[others], p / p.sum(), rtol=0, atol=1e-15)
    seen = []
    fit = choice_fit(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)), np.array([0, 1]),
                     logits=lambda *a, **k: seen.append(k) or np.zeros((2, 3)))
    assert fit["loglik"] == pytest.approx(-np.log(3)) and {"w", "temperature", "recency_sign", "similar"} <= set(seen[0])
