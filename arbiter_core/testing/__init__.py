"""The conformance kit: checks a plugin author runs over their components.

Each ``check_*`` function drives one component with inputs drawn by hypothesis
and raises :class:`AssertionError` with a message naming the component and the
rule it broke (hypothesis adds the shrunk falsifying example as a note). Call
them from an ordinary pytest test::

    from arbiter_core.testing import check_arbiter, check_sensor, FakeWorld

    def test_my_arbiter():
        check_arbiter(MyArbiter)                 # a class, an instance or a registered name

    def test_my_sensor():
        check_sensor(MySensor, FakeWorld())      # FakeWorld: no simulator needed

The component argument is always one of: a registered name (looked up in
``registry``, default the process-wide registry of :func:`arbiter_core.get_registry`),
a class (instantiated with ``params``) or a ready instance. Robots, sensors and
detectors named by the optional ``robot``/``sensors``/``detector`` arguments are
looked up the same way.

``check_arbiter(arbiter, *, registry=None, params=None, n=None, l=None, max_examples=50)``
    On random networks (P, I, C) and sequences of presentations with an
    :func:`~arbiter_core.reinforce` after each selection: :meth:`Arbiter.select`
    returns a :class:`~arbiter_core.Selection` whose ``alpha`` and ``chosen`` are
    Python ints in ``0..N-1``; ``alpha`` is an argmax of S1
    (:func:`arbiter_core.immune.strength_of_match`); ``select`` leaves the paratope
    and the idiotope as they were; the concentrations stay a finite, non-negative
    vector of length N; :meth:`Arbiter.statistics` at the end returns names mapped to
    finite numbers or None; after :meth:`Arbiter.reset` with a generator of the same
    seed, the same inputs give the same choices (so ``reset`` must forget all
    per-episode state). ``n``/``l`` pin the network size (default: drawn, N in
    1..16, L in 1..8). An arbiter may refuse a network it cannot work with (say,
    too few antibodies for its alternatives) by raising
    :class:`~arbiter_core.ArbiterInputError` from ``reset``; such examples are
    skipped (all of them refused is a failure). Any other network it must handle.
``check_sensor(sensor, world=None, *, registry=None, params=None, max_examples=30)``
    ``world`` must implement the protocols the sensor ``requires``; the default is
    a :class:`FakeWorld`, which implements every protocol of
    :mod:`arbiter_core.protocols` analytically, and whose robot is then placed at
    random poses. ``read`` returns something (not None), does not move the world,
    and returns the same reading after ``reset`` with a generator of the same seed.
``check_antibody(antibody, robot=None, *, sensors=None, registry=None, params=None, world=None, max_examples=30, steps=5)``
    Readings come from the robot's own sensors (``robot``: a
    :class:`~arbiter_core.RobotSpec` or a registered robot name; or ``sensors``:
    sensor names, classes or instances, or a mapping name -> any of those; default:
    the sensors the antibody ``needs``) read over a :class:`FakeWorld`. ``start``
    accepts them and ``command`` returns two finite real numbers ``(v, omega)``, for
    ``steps`` physics steps with the sensors the antibody ``needs`` re-read between
    them (as the episode loop does). Every name in ``needs`` must be a sensor of
    the robot.
``check_detector(detector, robot=None, *, sensors=None, registry=None, params=None, world=None, max_examples=30, iterations=6)``
    ``antigens`` is a non-empty tuple of names, ``priorities`` has one int per
    antigen, ``stall_antigens`` lie in ``0..L-1``. Over a short drive through the
    FakeWorld (standing still sometimes, so stall antigens can present) ``detect``
    returns a :class:`~arbiter_core.Presentation` of at least one antigen, every
    index in ``0..L-1``, and a dominant antigen of the highest priority among those
    presenting. Readings as for ``check_antibody`` (default: every registered sensor).
``check_reinforcer(reinforcer, robot=None, *, sensors=None, detector=None, registry=None, params=None, world=None, n_antigens=8, n_antibodies=16, max_examples=30)``
    ``reset`` works and ``score(before, after, presentation, outcome)`` returns a
    finite real number, for readings taken before and after a random motion in a
    FakeWorld, presentations from the robot's detector (``detector``, or the
    robot's; otherwise random ones over ``n_antigens`` antigens) and the motion's
    :class:`~arbiter_core.IterationOutcome`. Readings as for ``check_detector``.

``check_antibody``, ``check_detector`` and ``check_reinforcer`` take a ``world`` that
must be a :class:`FakeWorld` (default ``FakeWorld()``; pass your own size or markers);
``delta`` (default 0.5 s) is how long each drawn motion lasts.

Every check also takes ``max_examples`` and ``settings``: hypothesis settings whose
other options apply (e.g. ``settings(phases=[Phase.explicit, Phase.generate])`` to
skip shrinking in a fast CI job). An exception a component raises on valid input is
reported as an AssertionError naming the component and the call.

Strategies (hypothesis; also exported for authors' own properties):
:func:`paratopes`, :func:`idiotopes`, :func:`concentrations`, :func:`networks`,
:func:`presentations`, :func:`scenarios`, :func:`taus`, :func:`poses`.

Helpers that need no hypothesis: :class:`FakeWorld` (a round room, a robot, a few
markers on the wall; a complete :class:`~arbiter_core.protocols.Simulation`) and
:class:`ScriptedReinforcer` (taus from a list or a callable, for tests and examples).
"""
from __future__ import annotations

from .arbiter_checks import check_arbiter
from .fakeworld import FakeWorld
from .reinforcers import ScriptedReinforcer
from .robot_checks import check_antibody, check_detector, check_reinforcer, check_sensor
from .strategies import (MAX_L, MAX_N, TINY, concentrations, idiotopes, networks, paratopes, poses,
                         presentations, scenarios, taus)
from .values import same

__all__ = [
    "check_arbiter", "check_sensor", "check_antibody", "check_detector", "check_reinforcer",
    "paratopes", "idiotopes", "concentrations", "networks", "presentations", "scenarios",
    "taus", "poses", "FakeWorld", "ScriptedReinforcer", "same",
]
