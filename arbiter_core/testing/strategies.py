"""Hypothesis strategies for networks, presentations, taus and poses (also for authors' own properties)."""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import ArbiterInputError
from ..network import ImmuneNetwork, Presentation
from .hypothesis_support import need_hypothesis, st
from .fakeworld import FakeWorld


MAX_N = 16
MAX_L = 8


#: Drawn values below this are snapped to 0: tiny subnormal RL scores and concentrations mean
#: nothing, and they would only find floating-point underflow (tested separately) in every arbiter.
TINY = 1e-12


def _snap(x: float) -> float:
    return 0.0 if x < TINY else x


def _unit_floats(high: float = 1.0):
    # the corners (0, high, repeated values) find ties and zero rows far more often than uniform floats
    return st.one_of(st.sampled_from([0.0, 0.25 * high, 0.5 * high, high]),
                     st.floats(0.0, high, allow_nan=False, allow_infinity=False).map(_snap))


def _size(value: int | None, high: int):
    return st.just(int(value)) if value is not None else st.integers(1, high)


def paratopes(n: int, l: int, *, p_max: float = 1.0):
    """N x L paratopes with values in [0, p_max] (ties and zeros are frequent; values below
    :data:`TINY` are snapped to 0)."""
    need_hypothesis()
    return st.lists(_unit_floats(p_max), min_size=n * l, max_size=n * l).map(
        lambda v: np.array(v, dtype=float).reshape(n, l))


def idiotopes(n: int, l: int):
    """N x L idiotopes: all zeros, or values in [0, 1] (mostly 0, 0.5 or 1 as in Table 3)."""
    need_hypothesis()
    cell = st.one_of(st.sampled_from([0.0, 0.0, 0.5, 1.0]), st.floats(0.0, 1.0))
    return st.one_of(st.just(np.zeros((n, l))),
                     st.lists(cell, min_size=n * l, max_size=n * l).map(
                         lambda v: np.array(v, dtype=float).reshape(n, l)))


def concentrations(n: int):
    """Length-N concentration vectors: all ones (the start), or non-negative values up to 10
    (zeros frequent, values below :data:`TINY` snapped to 0)."""
    need_hypothesis()
    return st.one_of(st.just(np.ones(n)),
                     st.lists(st.one_of(st.just(0.0), st.floats(0.0, 10.0).map(_snap)), min_size=n, max_size=n).map(
                         lambda v: np.array(v, dtype=float)))


def networks(n: int | None = None, l: int | None = None, *, max_n: int = MAX_N, max_l: int = MAX_L):
    """:class:`ImmuneNetwork` values with random P, I and C (N, L drawn unless given)."""
    need_hypothesis()

    @st.composite
    def build(draw):
        N, L = draw(_size(n, max_n)), draw(_size(l, max_l))
        return ImmuneNetwork(draw(paratopes(N, L)), draw(idiotopes(N, L)), draw(concentrations(N)))
    return build()


def presentations(l: int, priorities: Sequence[int] | None = None):
    """Presentations over ``l`` antigens: a non-empty set presenting and a dominant one.

    With ``priorities`` the dominant antigen is the presenting one of highest
    priority (:meth:`Presentation.by_priority`); without, any presenting antigen.
    """
    need_hypothesis()
    if priorities is not None and len(priorities) != l:
        raise ArbiterInputError(f"priorities: expected {l} priorities, got {len(priorities)}")

    @st.composite
    def build(draw):
        pres = draw(st.sets(st.integers(0, l - 1), min_size=1, max_size=l))
        if priorities is not None:
            return Presentation.by_priority(pres, priorities)
        return Presentation(pres, draw(st.sampled_from(sorted(pres))))
    return build()


def taus(bound: float = 1.0):
    """RL scores in [-bound, bound], with 0 and the bounds frequent."""
    need_hypothesis()
    return st.one_of(st.sampled_from([0.0, 0.1, -0.1, bound, -bound]),
                     st.floats(-bound, bound, allow_nan=False))


def scenarios(n: int | None = None, l: int | None = None, *, max_steps: int = 6,
              priorities: Sequence[int] | None = None):
    """``(network, [(presentation, tau), ...], seed)``: what an arbiter meets in a short episode."""
    need_hypothesis()

    @st.composite
    def build(draw):
        net = draw(networks(n, l))
        L = net.n_antigens
        pri = priorities if priorities is not None and len(priorities) == L else None
        steps = draw(st.lists(st.tuples(presentations(L, pri), taus()), min_size=1, max_size=max_steps))
        return net, steps, draw(st.integers(0, 2 ** 32 - 1))
    return build()


def poses(world: FakeWorld):
    """Poses ``(x, y, theta)`` where the robot's footprint fits in a :class:`FakeWorld`."""
    need_hypothesis()
    reach = max(world.radius - world.robot_radius - 1e-6, 0.0)
    angle = st.floats(-math.pi, math.pi)
    return st.tuples(st.floats(0.0, 1.0), angle, angle).map(
        lambda t: (reach * math.sqrt(t[0]) * math.cos(t[1]), reach * math.sqrt(t[0]) * math.sin(t[1]), t[2]))
