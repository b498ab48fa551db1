"""The arbiter interface: ``choose(network, match, rng)`` is given the episode's one check and
match of the presentation (S1 and alpha, Eq. 6); an arbiter written for the earlier
``select(network, presentation, rng)`` still loads, runs and conforms, with a deprecation
warning naming the new form."""
from __future__ import annotations

import inspect
import math
import warnings

import numpy as np
import pytest

import arbiter_core as ac
from arbiter_core.testing import check_arbiter

D1 = np.random.default_rng(20100101).uniform(0.5, 0.75, (16, 8))
NEW_FORM = r"implement choose\(network, match, rng\) instead"


def old_softmax():
    """The plugin template's arbiter as docs/plugins.md and examples/plugin-template had it
    before ``choose``: it implements ``select`` and checks and matches the presentation itself."""
    class OldSoftmax(ac.Arbiter):
        """Softmax over S1 (Eq. 6), the earlier interface."""

        name = "old-softmax"

        def __init__(self, temperature: float = 0.1):
            t = float(temperature)
            if not (math.isfinite(t) and t > 0):
                raise ac.ArbiterInputError(f"temperature: expected a finite number > 0, got {temperature!r}")
            self.temperature = t

        def select(self, network, presentation, rng):
            presentation.validate(network.n_antigens)
            s1 = ac.strength_of_match(network.paratope, presentation)
            alpha = int(np.argmax(s1))
            p = np.exp((s1 - s1.max()) / self.temperature)
            p = p / p.sum()
            return ac.Selection(alpha, int(rng.choice(len(p), p=p)))
    return OldSoftmax


class NewSoftmax(ac.Arbiter):
    """Softmax over S1 (Eq. 6), implementing choose."""

    name = "new-softmax"

    def __init__(self, temperature: float = 0.1):
        self.temperature = temperature

    def choose(self, network, match, rng):
        p = np.exp((match.S1 - match.S1.max()) / self.temperature)
        p = p / p.sum()
        return ac.Selection(match.alpha, int(rng.choice(len(p), p=p)))


def test_the_old_form_is_adapted_with_a_warning_that_names_the_new_one():
    with pytest.warns(DeprecationWarning, match=NEW_FORM) as caught:
        cls = old_softmax()
    assert caught[0].filename == __file__                   # it points at the class statement
    assert not inspect.isabstract(cls)
    reg = ac.registry_from_plugins([])
    reg.add_arbiter(cls)
    assert reg.get("arbiter", "old-softmax") is cls


def test_the_new_form_warns_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        type("Quiet", (NewSoftmax,), {"name": "quiet"})


def test_an_old_form_arbiter_passes_the_conformance_kit_and_runs_an_episode_as_the_new_one():
    with pytest.warns(DeprecationWarning):
        cls = old_softmax()
    check_arbiter(cls, max_examples=20)
    check_arbiter(NewSoftmax, max_examples=20)
    old = ac.run_episode("M1", cls(), D1, seed=4, time_limit=20.0, robot="pioneer3dx")
    new = ac.run_episode("M1", NewSoftmax(), D1, seed=4, time_limit=20.0, robot="pioneer3dx")
    assert old.trace == new.trace and old.iterations == 40


def test_a_subclass_of_a_built_in_extending_select_is_still_called_by_the_episode():
    from arbiter_probabilistic import PRESET_CLASSES

    with pytest.warns(DeprecationWarning, match=NEW_FORM):
        class Counting(PRESET_CLASSES["R8"]):
            name = "counting-r8"
            calls = 0

            def select(self, network, presentation, rng=None):
                type(self).calls += 1
                return super().select(network, presentation, rng)

    counted = ac.run_episode("M1", Counting(), D1, seed=2, time_limit=10.0, robot="pioneer3dx")
    plain = ac.run_episode("M1", "R8", D1, seed=2, time_limit=10.0, robot="pioneer3dx")
    assert Counting.calls == counted.iterations == 20 and counted.trace == plain.trace


class Recorder(ac.Arbiter):
    """Keeps every match it is given."""

    name = "recorder"

    def __init__(self):
        self.matches = []

    def choose(self, network, match, rng=None):
        self.matches.append(match)
        return ac.Selection(match.alpha, match.alpha)


def test_the_episode_hands_the_arbiter_its_one_match_of_each_iteration():
    arb = Recorder()
    result = ac.run_episode("M1", arb, D1, seed=1, time_limit=5.0, robot="pioneer3dx")
    assert len(arb.matches) == result.iterations == 10
    for match, record in zip(arb.matches, result.trace):
        assert isinstance(match, ac.Match)
        assert tuple(match.S1.tolist()) == record.S1 and match.alpha == record.alpha
        assert sorted(match.presenting) == list(record.presenting) and match.dominant == record.dominant
        assert not match.S1.flags.writeable


def test_matching_checks_the_presentation_once_and_takes_alpha_lowest_index_first():
    net = ac.ImmuneNetwork(np.full((16, 8), 0.6))
    match = ac.matching(net, ac.Presentation({3, 7}, 7))
    assert match.alpha == 0 and np.array_equal(match.S1, ac.strength_of_match(net.paratope, match.presentation))
    with pytest.raises(ac.ArbiterInputError, match=r"^presenting: antigen index 8 out of range, expected 0\.\.7$"):
        ac.matching(net, ac.Presentation({3, 8}, 8))


@pytest.mark.parametrize("name", ["R6", "R8"])
def test_the_probabilistic_case_is_one_function(name):
    """``case()`` tells the case that ``choose`` then uses (the record's condition)."""
    arb = ac.create_arbiter(name)
    rng = np.random.default_rng(0)
    net = ac.ImmuneNetwork(D1.copy())
    arb.reset(net, rng)
    presentations = [ac.Presentation(p, max(p)) for p in ({3, 7}, {4, 5}, {3}, {4, 6}, {0, 4}, {3})] * 3
    for k, pres in enumerate(presentations):
        told = arb.case(net, pres)
        sel = arb.select(net, pres, rng)
        assert sel.record["condition"] == told
        ac.reinforce(net, sel, pres.dominant, tau=0.1 if k % 2 else -0.1)
