"""Bad input: an ArbiterInputError (a ValueError) naming the argument, never a silent NaN."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import arbiter_core as ac
from arbiter_core import ArbiterInputError
from arbiter_idiotypic import IdiotypicArbiter

P = np.full((16, 8), 0.6)


def raises_naming(argument, fn, *args, **kwargs):
    with pytest.raises(ArbiterInputError) as info:
        fn(*args, **kwargs)
    assert isinstance(info.value, ValueError)
    message = str(info.value)
    assert message.startswith(argument), f"message does not start with {argument!r}: {message!r}"
    assert "expected" in message, message
    return message


# -- the network --------------------------------------------------------------------------

@pytest.mark.parametrize("value", [np.full(8, 0.5), np.full((2, 3, 4), 0.5), np.zeros((0, 8)), np.zeros((16, 0)),
                                   "abc", [[0.5, 0.5], [0.5]]],
                         ids=["1-D", "3-D", "no-rows", "no-columns", "string", "ragged"])
def test_paratope_of_wrong_shape(value):
    raises_naming("paratope", ac.ImmuneNetwork, value)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_paratope_not_finite(bad):
    Pb = P.copy()
    Pb[3, 4] = bad
    assert "finite" in raises_naming("paratope", ac.ImmuneNetwork, Pb)


@pytest.mark.parametrize("bad", [-0.01, 1.01, 7.0])
def test_paratope_outside_unit_interval(bad):
    Pb = P.copy()
    Pb[0, 0] = bad
    raises_naming("paratope", ac.ImmuneNetwork, Pb)


def test_paratope_above_a_custom_p_max():
    raises_naming("paratope", ac.ImmuneNetwork, P, p_max=0.5)


@pytest.mark.parametrize("shape", [(8, 16), (16, 7), (15, 8), (16,)])
def test_idiotope_not_shaped_like_paratope(shape):
    raises_naming("idiotope", ac.ImmuneNetwork, P, np.zeros(shape))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_idiotope_not_finite(bad):
    I = np.zeros((16, 8))
    I[1, 1] = bad
    raises_naming("idiotope", ac.ImmuneNetwork, P, I)


@pytest.mark.parametrize("value", [np.ones(15), np.ones(17), np.ones((16, 1)), 1.0, ["a"] * 16],
                         ids=["short", "long", "2-D", "scalar", "strings"])
def test_concentrations_of_wrong_shape(value):
    raises_naming("concentrations", ac.ImmuneNetwork, P, ac.TABLE3_IDIOTOPE, value)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -1.0])
def test_concentrations_bad_values(bad):
    C = np.ones(16)
    C[5] = bad
    raises_naming("concentrations", ac.ImmuneNetwork, P, ac.TABLE3_IDIOTOPE, C)


# -- presentations --------------------------------------------------------------------------

def test_dominant_not_presenting():
    raises_naming("dominant", ac.Presentation, {3, 7}, 5)


def test_empty_presentation():
    raises_naming("dominant", ac.Presentation, set(), 0)
    raises_naming("presenting", ac.Presentation.by_priority, [], (0,) * 8)


@pytest.mark.parametrize("index", [8, 9, 100, -1])
def test_antigen_index_out_of_range_in_select(index):
    net = ac.ImmuneNetwork(P, ac.TABLE3_IDIOTOPE)
    before = net.concentrations.copy()
    pres = ac.Presentation({3, index}, index)
    message = raises_naming("presenting", IdiotypicArbiter().select, net, pres, np.random.default_rng(0))
    assert str(index) in message and "0..7" in message
    assert np.array_equal(net.concentrations, before)


def test_presentation_validate():
    raises_naming("presenting", ac.Presentation({0, 8}, 0).validate, 8)
    ac.Presentation({0, 7}, 7).validate(8)


# -- parameters --------------------------------------------------------------------------------

@pytest.mark.parametrize("argument,value", [
    ("b", 0), ("b", -1.0), ("b", np.nan), ("b", np.inf), ("b", "fast"), ("b", None),
    ("k1", -0.01), ("k1", -np.inf), ("k1", np.nan),
    ("k2", -0.01), ("k2", 1.0), ("k2", 1.5), ("k2", np.nan),
])
def test_bad_idiotypic_parameters(argument, value):
    message = raises_naming(argument, ac.create_arbiter, "idiotypic", **{argument: value})
    assert repr(value) in message or str(value) in message


@pytest.mark.parametrize("argument,value", [("k1", 0.0), ("k2", 0.0), ("k2", 0.999), ("b", 1e-9)])
def test_boundary_parameters_are_accepted(argument, value):
    ac.create_arbiter("idiotypic", **{argument: value})


def test_unknown_parameter_names_it_and_suggests():
    message = str(pytest.raises(ArbiterInputError, ac.create_arbiter, "idiotypic", k_1=0.5).value)
    assert message.startswith("arbiter 'idiotypic': unknown parameter 'k_1'")
    assert "did you mean 'k1'?" in message and "b, k1, k2" in message


def test_unknown_arbiter():
    with pytest.raises(ac.UnknownComponentError) as info:
        ac.create_arbiter("idiotipic")
    assert isinstance(info.value, ValueError) and isinstance(info.value, KeyError)
    assert str(info.value).startswith("unknown arbiter 'idiotipic'; did you mean 'idiotypic'? available: ")


# -- reinforcement ---------------------------------------------------------------------------------

@pytest.mark.parametrize("argument,kwargs", [
    ("chosen", dict(selection=16, dominant=0, tau=0.1)),
    ("chosen", dict(selection=-1, dominant=0, tau=0.1)),
    ("chosen", dict(selection=ac.Selection(0, 99), dominant=0, tau=0.1)),
    ("dominant", dict(selection=0, dominant=8, tau=0.1)),
    ("dominant", dict(selection=0, dominant=-1, tau=0.1)),
    ("tau", dict(selection=0, dominant=0, tau=np.nan)),
    ("tau", dict(selection=0, dominant=0, tau=np.inf)),
])
def test_bad_reinforcement(argument, kwargs):
    net = ac.ImmuneNetwork(P)
    before = net.paratope.copy()
    raises_naming(argument, ac.reinforce, net, **kwargs)
    assert np.array_equal(net.paratope, before) and net.last_tau is None


# -- never a silent NaN ----------------------------------------------------------------------------

def _select_quietly(net, b=80.0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return IdiotypicArbiter(b=b).select(net, ac.Presentation({0}, 0), np.random.default_rng(0))


@pytest.mark.parametrize("P_, C_", [([[1e-310], [0.0]], [0.0, 0.0]), ([[0.0], [0.0]], [1e-310, 0.0])],
                         ids=["subnormal-paratope", "subnormal-concentration"])
def test_subnormal_total_gives_finite_concentrations(P_, C_):
    net = ac.ImmuneNetwork(P_, np.zeros((2, 1)), concentrations=C_)
    _select_quietly(net, b=1.0)
    assert np.all(np.isfinite(net.concentrations)), net.concentrations
    assert net.concentrations.sum() == pytest.approx(2.0)


def test_huge_b_is_rejected_or_stays_finite():
    net = ac.ImmuneNetwork([[1.0], [1.0]], np.zeros((2, 1)))
    try:
        _select_quietly(net, b=1e308)
    except ArbiterInputError:
        return
    assert np.all(np.isfinite(net.concentrations)), net.concentrations


def test_nan_put_into_the_network_later_is_an_error():
    net = ac.ImmuneNetwork(P)
    net.paratope[2, 0] = np.nan
    with pytest.raises(ArbiterInputError):
        _select_quietly(net)


def test_one_line_joins_whitespace_and_names_a_silent_error():
    from arbiter_core.errors import one_line
    assert one_line(RuntimeError("disk on\n  fire\tsecond line ")) == "disk on fire second line"
    assert one_line(KeyboardInterrupt()) == "KeyboardInterrupt"
    assert one_line("a warning\nin two lines") == "a warning in two lines"
