"""The probabilistic arbiters R1-R9 of Table 4 and RL-only.

Statistical tests draw at fixed seeds, so they are deterministic: a chi-square
p-value above 0.001 at the fixed seed says the frequencies match Table 4.
"""
from __future__ import annotations

import copy
import pickle
import zlib

import numpy as np
import pytest
from scipy.stats import chisquare

import arbiter_core as ac
from arbiter_core import ArbiterInputError, ImmuneNetwork, Presentation, ranked, strength_of_match
from arbiter_core.immune import antigen_array
from arbiter_core.testing import check_arbiter
from arbiter_probabilistic import PRESET_CLASSES, PRESETS, ProbabilisticArbiter

DRAWS = 20_000
P_MIN = 0.001
PRESET_NAMES = ["rl-only", "R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9"]

# Table 4 of the paper, typed in again here (alpha, 2nd, 3rd, 4th best, in %), so the
# presets are checked against the paper and not against themselves.
TABLE4 = {
    ("R3", "always"): [80, 20],
    ("R4", "always"): [80, 10, 10],
    ("R5", "always"): [80, 10, 5, 5],
    ("R6", "failure"): [72, 14, 7, 7],
    ("R6", "success"): [86, 7, 3.5, 3.5],
    ("R7", "stalled"): [67, 16.5, 8.25, 8.25],
    ("R7", "free"): [85, 7.5, 3.75, 3.75],
    ("R8", "stalled"): [50, 25, 12.5, 12.5],
    ("R8", "free"): [87, 6.5, 3.25, 3.25],
    ("R9", "stalled"): [25, 37.5, 18.75, 18.75],
    ("R9", "free"): [98, 1, 0.5, 0.5],
}

STALLED = Presentation({1, 5}, 5)      # dominant antigen 5: stalled
BLOCKED = Presentation({5, 6}, 6)      # dominant antigen 6: blocked behind
FREE = Presentation({3, 7}, 7)         # neither
FREE2 = Presentation({0, 3}, 0)


def make_network(seed: int = 1, low: float = 0.5, high: float = 0.75) -> ImmuneNetwork:
    """16 x 8, initial values as in the paper (0.50 - 0.75): S1 ranks are distinct."""
    return ImmuneNetwork(np.random.default_rng(seed).uniform(low, high, (16, 8)), ac.TABLE3_IDIOTOPE)


def rank_of(P: np.ndarray, pres: Presentation) -> np.ndarray:
    order = ranked(strength_of_match(P, pres))
    pos = np.empty(len(order), dtype=int)
    pos[order] = np.arange(len(order))
    return pos


# -- registration, presets, configuration -----------------------------------------

def test_all_presets_registered_by_this_plugin():
    reg = ac.get_registry()
    for name in ["probabilistic", *PRESET_NAMES]:
        entry = reg.entry("arbiter", name)
        assert entry.plugin == "probabilistic"
        assert issubclass(entry.obj, ProbabilisticArbiter)
        assert entry.obj.uses_concentrations is False
        assert entry.description


def test_presets_are_table4_exactly():
    for (name, case), pct in TABLE4.items():
        weights = PRESETS[name]["cases"][case]["weights"]
        assert weights == pytest.approx([p / 100 for p in pct], abs=1e-15), (name, case)
    assert PRESETS["R1"]["cases"]["always"] == {"mu": 0.2, "alternative": "uniform"}
    assert PRESETS["R2"]["cases"]["always"] == {"mu": 0.2, "alternative": "roulette"}
    assert PRESETS["rl-only"]["cases"]["always"] == {"weights": [1.0]}
    for name in ("R7", "R8", "R9"):
        assert PRESETS[name]["stall_antigens"] == [5, 6]


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_preset_equals_its_configuration(name):
    preset = ac.create_arbiter(name)
    configured = ac.create_arbiter("probabilistic", **copy.deepcopy(PRESETS[name]))
    assert preset.config == configured.config == PRESETS[name]
    assert ac.create_arbiter("probabilistic", **preset.config).config == preset.config
    assert PRESET_CLASSES[name]().config == preset.config
    # identical behaviour over a mixed sequence of presentations and RL outcomes
    net_a, net_b = make_network(3), make_network(3)
    rng_a, rng_b = np.random.default_rng(11), np.random.default_rng(11)
    preset.reset(net_a, rng_a)
    configured.reset(net_b, rng_b)
    seq = [FREE, STALLED, FREE, FREE, BLOCKED, FREE2, FREE, FREE]
    taus = [None, 0.2, -0.3, 0.0, 0.1, -0.1, 0.4, -0.2]
    for k in range(4000):
        pres = seq[k % len(seq)]
        net_a.last_tau = net_b.last_tau = taus[k % len(taus)]
        a = preset.select(net_a, pres, rng_a)
        b = configured.select(net_b, pres, rng_b)
        assert (a.alpha, a.chosen, dict(a.record)) == (b.alpha, b.chosen, dict(b.record))


def test_min_antibodies():
    want = {"rl-only": 1, "R1": 2, "R2": 2, "R3": 2, "R4": 3, "R5": 4, "R6": 4, "R7": 4, "R8": 4, "R9": 4}
    assert {n: ac.create_arbiter(n).min_antibodies for n in PRESET_NAMES} == want
    trailing = ac.create_arbiter("probabilistic", cases={"always": {"weights": [0.5, 0.5, 0.0, 0.0]}})
    assert trailing.min_antibodies == 2


def test_default_probabilistic_is_r1():
    assert ac.create_arbiter("probabilistic").config == PRESETS["R1"]


def test_pickle_round_trip_keeps_state_and_behaviour():
    arb = ac.create_arbiter("R8")
    net = make_network()
    rng = np.random.default_rng(0)
    arb.reset(net, rng)
    arb.select(net, STALLED, rng)                   # previous dominant now 5
    clone = pickle.loads(pickle.dumps(arb))
    assert clone.name == "R8" and clone.config == arb.config
    assert clone.case(net, FREE) == "stalled"
    r1, r2 = np.random.default_rng(5), np.random.default_rng(5)
    for pres in [FREE, FREE, STALLED, FREE] * 50:
        a, b = arb.select(net, pres, r1), clone.select(net, pres, r2)
        assert (a.alpha, a.chosen) == (b.alpha, b.chosen)


def test_r10_is_configuration():
    """A new scheme without code: roulette when stalled, 2nd best 10% otherwise."""
    arb = ac.create_arbiter("probabilistic", condition="stall", stall_antigens=[6], cases={
        "stalled": {"mu": 0.5, "alternative": "roulette"},
        "free": {"weights": [0.9, 0.1]}})
    net = make_network()
    rng = np.random.default_rng(0)
    arb.reset(net, rng)
    assert arb.select(net, STALLED, rng).record["condition"] == "free"   # 5 is not a stall antigen here
    assert arb.select(net, BLOCKED, rng).record["condition"] == "stalled"


# -- S1, alpha and ranks ------------------------------------------------------------

def _presentations(rng, L, count):
    out = []
    for _ in range(count):
        pres = set(rng.choice(L, size=rng.integers(1, L + 1), replace=False).tolist())
        out.append(Presentation(pres, rng.choice(sorted(pres))))
    return out


def test_s1_is_eq6():
    """The S1 the arbiters rank by (arbiter_core.strength_of_match, computed as
    2 P[:, d] + 0.25 * the other presenting columns) is Eq. 6 with G of Eq. 3: the
    same up to rounding, and exactly the same (ties included) on values whose sums
    are exact."""
    rng = np.random.default_rng(7)
    for grid in (False, True):
        for _ in range(300):
            if grid:
                P = rng.choice([0.0, 0.125, 0.25, 0.5, 1.0], size=(16, 8))
            else:
                P = rng.uniform(0, 1, (16, 8))
                P[rng.random(P.shape) < 0.3] = 0.0
            for pres in _presentations(rng, 8, 5):
                eq6 = (P * antigen_array(P, pres)).sum(axis=1)
                S1 = strength_of_match(P, pres)
                if grid:
                    assert np.array_equal(S1, eq6)
                else:
                    np.testing.assert_allclose(S1, eq6, rtol=1e-14, atol=0)


@pytest.mark.parametrize("rank", [0, 1, 2, 3, 15])
def test_ranks_follow_ranked_with_lowest_index_on_ties(rank):
    """Weights that always pick one rank pick ranked(S1)[rank], ties included."""
    weights = [0.0] * (rank + 1)
    weights[rank] = 1.0
    arb = ac.create_arbiter("probabilistic", cases={"always": {"weights": weights}})
    rng = np.random.default_rng(rank)
    for _ in range(300):
        P = rng.choice([0.0, 0.25, 0.5, 1.0], size=(16, 8))      # many exact ties
        net = ImmuneNetwork(P)
        for pres in _presentations(rng, 8, 3):
            order = ranked(strength_of_match(P, pres))
            sel = arb.select(net, pres, rng)
            assert sel.alpha == order[0] == int(np.argmax(strength_of_match(P, pres)))
            assert sel.chosen == order[rank]
            assert sel.differs == (rank != 0)


def test_rl_only_always_alpha():
    arb = ac.create_arbiter("rl-only")
    rng = np.random.default_rng(3)
    for _ in range(DRAWS // 10):
        P = rng.uniform(0, 1, (16, 8))
        net = ImmuneNetwork(P)
        for pres in _presentations(rng, 8, 10):
            sel = arb.select(net, pres, rng)
            assert sel.chosen == sel.alpha == int(np.argmax(strength_of_match(P, pres)))
            assert not sel.differs


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_select_leaves_network_alone(name):
    arb = ac.create_arbiter(name)
    net = make_network()
    P0, C0 = net.paratope.copy(), net.concentrations.copy()
    rng = np.random.default_rng(0)
    arb.reset(net, rng)
    for pres in [FREE, STALLED, BLOCKED, FREE2] * 100:
        sel = arb.select(net, pres, rng)
        assert 0 <= sel.alpha < 16 and 0 <= sel.chosen < 16
        assert isinstance(sel.alpha, int) and isinstance(sel.chosen, int)
    assert np.array_equal(net.paratope, P0) and np.array_equal(net.concentrations, C0)


# -- Table 4 frequencies ------------------------------------------------------------

def _drive(name, case):
    """(arbiter, network, per-draw setup) putting the arbiter in ``case``."""
    arb = ac.create_arbiter(name)
    net = make_network(seed=len(name) + len(case))
    if case == "success":
        net.last_tau = 0.25
    elif case == "failure":
        net.last_tau = -0.25
    return arb, net


def _rank_counts(arb, net, presentations, draws, seed):
    """Cycle through ``presentations`` ``draws`` times; count the S1 rank of the antibody
    chosen on the last presentation of each cycle (and the cases seen there)."""
    rng = np.random.default_rng(seed)
    arb.reset(net, rng)
    pos = [rank_of(net.paratope, p) for p in presentations]
    counts = np.zeros(net.n_antibodies, dtype=int)
    cases = set()
    n = len(presentations)
    for k in range(draws * n):
        i = k % n
        sel = arb.select(net, presentations[i], rng)
        if i == n - 1:
            counts[pos[i][sel.chosen]] += 1
            cases.add(sel.record["condition"])
        assert pos[i][sel.alpha] == 0
    return counts, cases


@pytest.mark.parametrize("name,case", list(TABLE4))
def test_table4_frequencies(name, case):
    arb, net = _drive(name, case)
    pres = {"stalled": STALLED, "free": FREE}.get(case, FREE)
    counts, cases = _rank_counts(arb, net, [pres], DRAWS, seed=zlib.crc32(f"{name}/{case}".encode()))
    assert cases == {case}
    pct = np.array(TABLE4[name, case], dtype=float)
    k = len(pct)
    assert counts[k:].sum() == 0, f"ranks beyond the {k}th best drawn: {counts}"
    assert counts.sum() == DRAWS
    p = chisquare(counts[:k], DRAWS * pct / 100).pvalue
    assert p > P_MIN, (name, case, counts[:k], p)


@pytest.mark.parametrize("name", ["R7", "R8", "R9"])
def test_stall_via_previous_dominant(name):
    """Dominant 3 right after dominant 6 is stalled (the previous antigen was 6):
    Table 4's stalled frequencies on those iterations alone."""
    arb = ac.create_arbiter(name)
    net = make_network(seed=9)
    counts, cases = _rank_counts(arb, net, [BLOCKED, FREE], DRAWS, seed=zlib.crc32(f"{name}/previous".encode()))
    assert cases == {"stalled"}
    pct = np.array(TABLE4[name, "stalled"], dtype=float)
    assert counts[4:].sum() == 0 and counts.sum() == DRAWS
    assert chisquare(counts[:4], DRAWS * pct / 100).pvalue > P_MIN


@pytest.mark.parametrize("name", ["R7", "R8", "R9"])
def test_stall_condition_sequence(name):
    arb = ac.create_arbiter(name)
    net = make_network()
    rng = np.random.default_rng(0)
    arb.reset(net, rng)
    seq = [FREE, STALLED, FREE, FREE, BLOCKED, FREE2, FREE2, STALLED, BLOCKED, FREE]
    want = ["free", "stalled", "stalled", "free", "stalled", "stalled", "free", "stalled", "stalled", "stalled"]
    got = []
    for pres in seq:
        assert arb.case(net, pres) == (w := want[len(got)])
        got.append(arb.select(net, pres, rng).record["condition"])
        assert got[-1] == w
    assert got == want
    arb.reset(net, rng)                                   # reset forgets the previous antigen
    assert arb.select(net, FREE, rng).record["condition"] == "free"


def test_r6_condition_follows_network_last_tau():
    arb = ac.create_arbiter("R6")
    net = make_network()
    rng = np.random.default_rng(0)
    arb.reset(net, rng)
    assert net.last_tau is None
    assert arb.select(net, FREE, rng).record["condition"] == "success"       # first iteration
    for tau, case in [(-0.5, "failure"), (0.0, "failure"), (1e-12, "success"), (0.3, "success"),
                      (-1e-12, "failure")]:
        sel = arb.select(net, FREE, rng)
        ac.reinforce(net, sel, FREE.dominant, tau)                            # through the core
        assert net.last_tau == tau
        assert arb.select(net, FREE, rng).record["condition"] == case
    net2 = make_network()
    assert ac.create_arbiter("R6", first_case="failure").select(net2, FREE, rng).record["condition"] == "failure"


def test_r1_uniform_over_the_others():
    arb = ac.create_arbiter("R1")
    net = make_network(seed=5)
    rng = np.random.default_rng(99)
    alpha = int(np.argmax(strength_of_match(net.paratope, FREE)))
    counts = np.zeros(16, dtype=int)
    n = 2 * DRAWS
    for _ in range(n):
        sel = arb.select(net, FREE, rng)
        assert sel.alpha == alpha
        counts[sel.chosen] += 1
    assert chisquare([counts[alpha], n - counts[alpha]], [0.8 * n, 0.2 * n]).pvalue > P_MIN
    others = np.delete(counts, alpha)
    assert (others > 0).all()
    assert chisquare(others).pvalue > P_MIN


def _roulette_network():
    """alpha (row 7) is best by S1 but not by P[:, d]; rows 2 and 11 have P[i, d] = 0."""
    rng = np.random.default_rng(17)
    P = rng.uniform(0.0, 0.3, (16, 8))
    d, others = 7, [0, 3, 4]
    P[:, d] = rng.uniform(0.2, 1.0, 16)
    P[[2, 11], d] = 0.0
    P[7, d], P[7, others] = 0.9, 1.0
    P[12, d] = 0.95
    return ImmuneNetwork(P), Presentation({d, *others}, d)


def test_r2_proportional_to_rl_score_without_alpha():
    net, pres = _roulette_network()
    arb = ac.create_arbiter("R2")
    rng = np.random.default_rng(2024)
    alpha = int(np.argmax(strength_of_match(net.paratope, pres)))
    col = net.paratope[:, pres.dominant]
    assert alpha == 7 and col.argmax() != alpha
    counts = np.zeros(16, dtype=int)
    n = 2 * DRAWS
    for _ in range(n):
        sel = arb.select(net, pres, rng)
        assert sel.alpha == alpha
        counts[sel.chosen] += 1
    assert chisquare([counts[alpha], n - counts[alpha]], [0.8 * n, 0.2 * n]).pvalue > P_MIN
    assert counts[2] == counts[11] == 0                      # zero RL score: never drawn
    mask = col > 0
    mask[alpha] = False
    expected = col[mask] / col[mask].sum() * (n - counts[alpha])
    assert chisquare(counts[mask], expected).pvalue > P_MIN


@pytest.mark.parametrize("alpha_score", [0.5, 0.0])
def test_r2_all_zero_column_is_uniform_over_the_others(alpha_score):
    """Column zero apart from alpha (Eq. 15 would redraw alpha forever), or all zero
    (Eq. 15 is 0/0): uniform over the others."""
    P = np.full((16, 8), 0.1)
    P[:, 7] = 0.0
    P[4, 7] = alpha_score
    P[4, 3] = 0.9                                           # alpha = 4 either way
    net, pres = ImmuneNetwork(P), Presentation({3, 7}, 7)
    arb = ac.create_arbiter("probabilistic", cases={"always": {"mu": 1.0, "alternative": "roulette"}})
    rng = np.random.default_rng(8)
    counts = np.zeros(16, dtype=int)
    for _ in range(DRAWS):
        sel = arb.select(net, pres, rng)
        assert sel.alpha == 4 and sel.chosen != 4
        counts[sel.chosen] += 1
    assert chisquare(np.delete(counts, 4)).pvalue > P_MIN


@pytest.mark.parametrize("alternative", ["uniform", "roulette"])
def test_mu_zero_and_one(alternative):
    net = make_network()
    rng = np.random.default_rng(1)
    never = ac.create_arbiter("probabilistic", cases={"always": {"mu": 0, "alternative": alternative}})
    always = ac.create_arbiter("probabilistic", cases={"always": {"mu": 1, "alternative": alternative}})
    for pres in [FREE, STALLED, FREE2] * 200:
        assert not never.select(net, pres, rng).differs
        assert always.select(net, pres, rng).differs


def test_two_antibodies():
    net = ImmuneNetwork([[0.2, 0.5], [0.6, 0.1]], np.zeros((2, 2)))
    pres = Presentation({0}, 0)
    rng = np.random.default_rng(0)
    for cases in ({"always": {"mu": 1, "alternative": "uniform"}},
                  {"always": {"mu": 1, "alternative": "roulette"}},
                  {"always": {"weights": [0.0, 1.0, 0.0, 0.0]}}):          # trailing zeros need no antibody
        arb = ac.create_arbiter("probabilistic", cases=cases)
        arb.reset(net, rng)
        for _ in range(50):
            sel = arb.select(net, pres, rng)
            assert (sel.alpha, sel.chosen) == (1, 0)


def test_weights_within_tolerance_accepted():
    ac.create_arbiter("probabilistic", cases={"always": {"weights": [0.5, 0.5 + 5e-10]}})
    ac.create_arbiter("probabilistic", cases={"always": {"weights": (0.5, 0.5 - 5e-10)}})
    ac.create_arbiter("probabilistic", cases={"always": {"weights": np.array([0.25, 0.75])}})


# -- bad input ------------------------------------------------------------------------

def _always(case):
    return {"condition": "always", "cases": {"always": case}}


def _stall(stalled, free=None):
    return {"condition": "stall",
            "cases": {"stalled": stalled, "free": free or {"weights": [1.0]}}}


BAD = [
    (_always({"weights": [0.5, 0.4]}), ["cases.always.weights", "summing to 1"]),
    (_always({"weights": [0.5, 0.5 + 2e-9]}), ["cases.always.weights", "summing to 1"]),
    (_stall({"weights": [0.5, 0.25, 0.125]}), ["cases.stalled.weights", "summing to 1"]),
    (_stall({"weights": [1.0]}, {"weights": [0.9, 0.2, -0.1]}), ["cases.free.weights[2]", ">= 0"]),
    (_always({"weights": [1.2, -0.2]}), ["cases.always.weights[1]", ">= 0"]),
    (_always({"weights": []}), ["cases.always.weights", "non-empty list"]),
    (_always({"weights": "0.8 0.2"}), ["cases.always.weights", "list"]),
    (_always({"weights": ["a", 1.0]}), ["cases.always.weights[0]", "number"]),
    (_always({"weights": [True]}), ["cases.always.weights[0]", "number"]),
    (_always({"weights": [float("nan"), 1.0]}), ["cases.always.weights[0]", "finite"]),
    (_always({"weight": [1.0]}), ["cases.always", "unknown key 'weight'"]),
    (_always({"weights": [1.0], "mu": 0.2}), ["cases.always", "cannot be combined"]),
    (_always({"mu": 0.2}), ["cases.always", "missing 'alternative'"]),
    (_always({"alternative": "uniform"}), ["cases.always", "missing 'mu'"]),
    (_always({"mu": 1.5, "alternative": "uniform"}), ["cases.always.mu", "<= 1"]),
    (_always({"mu": -0.1, "alternative": "uniform"}), ["cases.always.mu", ">= 0"]),
    (_always({"mu": "0.2", "alternative": "uniform"}), ["cases.always.mu", "number"]),
    (_always({"mu": 0.2, "alternative": "softmax"}), ["cases.always.alternative", "uniform, roulette"]),
    (_always([0.8, 0.2]), ["cases.always", "mapping"]),
    ({"condition": "stalls", "cases": {}}, ["condition", "always, rl_outcome, stall"]),
    ({"condition": 3, "cases": {}}, ["condition", "expected one of"]),
    ({"condition": "stall", "cases": None}, ["cases", "'stalled' and 'free'"]),
    ({"condition": "stall", "cases": {"stalled": {"weights": [1]}}}, ["cases", "missing case 'free'"]),
    ({"condition": "stall", "cases": {"stalled": {"weights": [1]}, "free": {"weights": [1]},
                                      "other": {"weights": [1]}}}, ["cases", "unknown case 'other'"]),
    ({"condition": "rl_outcome", "cases": {"always": {"weights": [1]}}}, ["cases", "unknown case 'always'",
                                                                         "'success' and 'failure'"]),
    ({**_stall({"weights": [1]}), "stall_antigens": []}, ["stall_antigens", "non-empty list"]),
    ({**_stall({"weights": [1]}), "stall_antigens": [5, -1]}, ["stall_antigens[1]", "integer >= 0"]),
    ({**_stall({"weights": [1]}), "stall_antigens": 5}, ["stall_antigens", "list"]),
    ({**_always({"weights": [1]}), "stall_antigens": [5]}, ["stall_antigens", "only used with condition 'stall'"]),
    ({**_always({"weights": [1]}), "first_case": "success"}, ["first_case", "only used with condition 'rl_outcome'"]),
    ({**PRESETS["R6"], "first_case": "maybe"}, ["first_case", "'success' and 'failure'"]),
]


@pytest.mark.parametrize("params,words", BAD, ids=[w[0] + ":" + w[1] for _, w in BAD])
def test_bad_input_names_the_key(params, words):
    with pytest.raises(ArbiterInputError) as err:
        ac.create_arbiter("probabilistic", **copy.deepcopy(params))
    for word in words:
        assert word in str(err.value), str(err.value)


def test_unknown_parameter_names_it():
    with pytest.raises(ArbiterInputError, match="condtion"):
        ac.create_arbiter("probabilistic", condtion="stall")
    with pytest.raises(ArbiterInputError, match="cases"):
        ac.create_arbiter("R8", cases={})                   # presets fix Table 4
    with pytest.raises(ArbiterInputError, match="stall_antigens"):
        ac.create_arbiter("R8", stall_antigens=["5"])


@pytest.mark.parametrize("name,n,path", [("R5", 3, "cases.always.weights"), ("R4", 2, "cases.always.weights"),
                                         ("R8", 3, "cases.stalled.weights"), ("R1", 1, "cases.always.mu"),
                                         ("R2", 1, "cases.always.mu")])
def test_rank_beyond_n_minus_1(name, n, path):
    arb = ac.create_arbiter(name)
    net = ImmuneNetwork(np.full((n, 8), 0.5), np.zeros((n, 8)))
    rng = np.random.default_rng(0)
    with pytest.raises(ArbiterInputError) as err:
        arb.reset(net, rng)
    assert path in str(err.value) and f"N={n}" in str(err.value)
    with pytest.raises(ArbiterInputError) as err:
        arb.select(net, FREE, rng)
    assert path in str(err.value)


def test_presentation_out_of_range():
    arb = ac.create_arbiter("R5")
    net = ImmuneNetwork(np.full((16, 4), 0.5), np.zeros((16, 4)))
    with pytest.raises(ArbiterInputError, match="antigen index 7"):
        arb.select(net, FREE, np.random.default_rng(0))


# -- conformance ----------------------------------------------------------------------

@pytest.mark.parametrize("name", ["probabilistic", *PRESET_NAMES])
def test_check_arbiter(name):
    """The conformance kit, on the paper's N = 16 and on the smallest N the scheme
    supports (a rank beyond N - 1 is an input error by design, so N is pinned)."""
    check_arbiter(name, n=16, max_examples=25)
    check_arbiter(name, n=ac.create_arbiter(name).min_antibodies, max_examples=10)


# -- the {mu, ranks} case form (the R7-R9 family with any stall mu) ---------------------

@pytest.mark.parametrize("name", ["R5", "R7", "R8", "R9"])
def test_ranks_form_equals_table4_weights(name):
    """{mu: m, ranks: [2, 1, 1]} is Table 4's alpha / 2nd / 3rd / 4th split for every R5-R9 case."""
    for case in ("always", "stalled", "free"):
        if (name, case) not in TABLE4:
            continue
        pct = TABLE4[name, case]
        mu = 1 - pct[0] / 100
        ranked_arb = ac.create_arbiter("probabilistic", **{
            "condition": "stall" if case != "always" else "always",
            "cases": {c: {"mu": mu, "ranks": [2, 1, 1]} for c in (("stalled", "free") if case != "always" else ("always",))}})
        weights_arb = ac.create_arbiter("probabilistic", **{
            "condition": "stall" if case != "always" else "always",
            "cases": {c: {"weights": [1 - mu, mu / 2, mu / 4, mu / 4]}
                      for c in (("stalled", "free") if case != "always" else ("always",))}})
        pres = STALLED if case == "stalled" else FREE
        net_a, net_b = make_network(3), make_network(3)
        ra, rb = np.random.default_rng(5), np.random.default_rng(5)
        ranked_arb.reset(net_a, ra)
        weights_arb.reset(net_b, rb)
        got = [ranked_arb.select(net_a, pres, ra).chosen for _ in range(2000)]
        want = [weights_arb.select(net_b, pres, rb).chosen for _ in range(2000)]
        assert got == want, (name, case)


@pytest.mark.parametrize("mu", [0.0, 0.1, 0.33, 0.9, 1.0])
def test_ranks_form_frequencies(mu):
    arb = ac.create_arbiter("probabilistic", condition="always", cases={"always": {"mu": mu, "ranks": [2, 1, 1]}})
    net = make_network(seed=4)
    counts, _ = _rank_counts(arb, net, [FREE], DRAWS, seed=int(mu * 1000) + 7)
    expected = np.array([1 - mu, mu / 2, mu / 4, mu / 4]) * DRAWS
    assert counts[4:].sum() == 0 and counts.sum() == DRAWS
    keep = expected > 0
    assert np.all(counts[:4][~keep] == 0)
    if keep.sum() > 1:
        assert chisquare(counts[:4][keep], expected[keep]).pvalue > P_MIN
    assert arb.config["cases"]["always"] == {"mu": mu, "ranks": [2.0, 1.0, 1.0]}
    assert arb.min_antibodies == (1 if mu == 0 else 4)


@pytest.mark.parametrize("spec,words", [
    ({"mu": 0.2, "ranks": []}, ["cases.always.ranks", "non-empty list"]),
    ({"mu": 0.2, "ranks": [0, 0]}, ["cases.always.ranks", "weight > 0"]),
    ({"mu": 0.2, "ranks": [2, -1]}, ["cases.always.ranks[1]", ">= 0"]),
    ({"mu": 1.2, "ranks": [1]}, ["cases.always.mu", "<= 1"]),
    ({"mu": 0.2, "ranks": [1], "alternative": "uniform"}, ["cases.always", "'ranks' goes with 'mu' alone"]),
    ({"ranks": [1]}, ["cases.always", "'ranks' goes with 'mu' alone"]),
])
def test_ranks_form_bad_input(spec, words):
    with pytest.raises(ArbiterInputError) as err:
        ac.create_arbiter("probabilistic", condition="always", cases={"always": spec})
    for word in words:
        assert word in str(err.value), str(err.value)
