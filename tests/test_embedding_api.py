"""The embedding API's traps: the default idiotope, a missing generator,
and R7-R9's stall antigens as docs/embedding.md states them."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import arbiter_core as ac
from arbiter_core import ArbiterInputError, ImmuneNetwork, Presentation

DOC = Path(__file__).resolve().parents[1] / "docs" / "embedding.md"
PROBABILISTIC = ["rl-only", "R1", "R2", "R3", "R4", "R5", "R6", "R7", "R8", "R9"]


def test_a_16_x_8_paratope_gets_table_3():
    net = ImmuneNetwork(np.full((16, 8), 0.5))
    assert np.array_equal(net.idiotope, ac.TABLE3_IDIOTOPE)
    net.idiotope[0, 0] = 0.0                         # the network's own copy
    assert ac.TABLE3_IDIOTOPE[0, 0] == 0.5


def test_the_default_idiotope_suppresses_as_table_3_does():
    P = np.random.default_rng(4).uniform(0.5, 0.75, (16, 8))
    pres = Presentation({0, 2}, 0)
    arb = ac.create_arbiter("idiotypic")
    by_default = [arb.select(net, pres).chosen for net in [ImmuneNetwork(P)] for _ in range(20)]
    explicit = [arb.select(net, pres).chosen for net in [ImmuneNetwork(P, ac.TABLE3_IDIOTOPE)] for _ in range(20)]
    assert by_default == explicit


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 20), st.integers(1, 10))
def test_other_shapes_require_an_idiotope(n, l):
    P = np.full((n, l), 0.5)
    if (n, l) == (16, 8):
        assert np.array_equal(ImmuneNetwork(P).idiotope, ac.TABLE3_IDIOTOPE)
        return
    with pytest.raises(ArbiterInputError) as err:
        ImmuneNetwork(P)
    msg = str(err.value)
    assert msg.startswith("idiotope: required for a ") and f"{n} x {l} paratope" in msg and "\n" not in msg
    assert np.array_equal(ImmuneNetwork(P, np.zeros((n, l))).idiotope, np.zeros((n, l)))


@pytest.mark.parametrize("name", PROBABILISTIC)
@pytest.mark.parametrize("rng", [None, 7], ids=["missing", "an-int"])
def test_select_without_a_generator_is_a_clear_error(name, rng):
    net, pres = ImmuneNetwork(np.full((16, 8), 0.5)), Presentation({5}, 5)
    arb = ac.create_arbiter(name)
    arb.reset(net)
    with pytest.raises(ArbiterInputError) as err:
        arb.select(net, pres) if rng is None else arb.select(net, pres, rng)
    assert str(err.value) == (f"select: arbiter {name!r} draws its choices from rng: pass a numpy Generator, "
                              f"e.g. rng=numpy.random.default_rng(seed), got {type(rng).__name__}")
    # the failed call changed nothing: the same seed then gives a fresh arbiter's choices
    fresh = ac.create_arbiter(name)
    fresh.reset(net)
    a, b = np.random.default_rng(1), np.random.default_rng(1)
    frees = [Presentation({3}, 3)] * 30
    assert [arb.select(net, p, a) for p in frees] == [fresh.select(net, p, b) for p in frees]


def test_the_idiotypic_arbiter_needs_no_generator():
    P = np.random.default_rng(2).uniform(0.2, 0.9, (16, 8))
    pres = [Presentation({j, 3}, j) for j in (0, 1, 3, 4, 7)] * 4
    n1, n2 = ImmuneNetwork(P), ImmuneNetwork(P)
    arb = ac.create_arbiter("idiotypic")
    with_rng = [arb.select(n1, p, np.random.default_rng(0)) for p in pres]
    without = [arb.select(n2, p) for p in pres]
    assert with_rng == without and np.array_equal(n1.concentrations, n2.concentrations)


@pytest.mark.parametrize("name", ["R7", "R8", "R9"])
def test_stall_antigens_are_5_and_6_unless_set_as_the_doc_says(name):
    text = " ".join(DOC.read_text(encoding="utf-8").split())
    assert "**5 or 6**" in text and 'ac.create_arbiter("R8", stall_antigens=[2])' in text
    net = ImmuneNetwork(np.full((16, 8), 0.5))
    default, moved = ac.create_arbiter(name), ac.create_arbiter(name, stall_antigens=[2])
    assert [default.case(net, Presentation({j}, j)) for j in range(8)] == \
        ["free"] * 5 + ["stalled", "stalled", "free"]
    assert [moved.case(net, Presentation({j}, j)) for j in range(8)] == \
        ["free", "free", "stalled"] + ["free"] * 5


def test_the_docs_yaml_form_of_moved_stall_antigens_validates(tmp_path):
    from arbiter_core.experiments import ConfigError, load_experiment
    line = "R8: {arbiter: R8, params: {stall_antigens: [2]}}"
    assert line in " ".join(DOC.read_text(encoding="utf-8").split())
    cfg = tmp_path / "moved.yaml"
    cfg.write_text(f"name: moved\nseed: 1\nrobot: pioneer3dx\nsystems:\n  {line}\n"
                   "stages:\n  - {name: m1, world: M1, systems: [R8], runs: {D1: 1}}\n")
    exp = load_experiment(cfg)
    assert exp.total_runs == 1
    cfg.write_text(cfg.read_text().replace("[2]", "[-2]"))
    with pytest.raises(ConfigError, match=r"stall_antigens\[0\]: expected an antigen index"):
        load_experiment(cfg)
