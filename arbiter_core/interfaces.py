"""The component interfaces a plugin implements.

Each component class has a class-level ``name`` under which it is registered and
looked up. Only the one method the episode loop cannot do without is abstract;
every lifecycle method has a no-op default. Constructors take keyword parameters
only; those are what a YAML experiment or :func:`arbiter_core.create` passes.
"""
from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .figures import RunFigure
from .immune import Match, matching
from .network import ImmuneNetwork, Presentation, Selection

#: Sensor readings of one moment, keyed by sensor name.
Readings = Mapping[str, Any]


class Sensor(ABC):
    """A sensor model: turns what the world offers (a core protocol) into a reading.

    ``requires`` lists the protocols of :mod:`arbiter_core.protocols` the world must
    implement for this sensor to work.
    """

    name: ClassVar[str] = ""
    requires: ClassVar[tuple[type, ...]] = ()

    def reset(self, rng: np.random.Generator) -> None:
        """Called once at the start of every episode, before the first read.

        Keep ``rng`` if the sensor is noisy; reset any internal state.
        """

    @abstractmethod
    def read(self, world: Any) -> Any:
        """Called at the start of every iteration, and at every physics step for
        the sensors a running antibody ``needs``. Return the reading (any object
        the detectors, antibodies and reinforcer of the same robot understand)."""


class AntigenDetector(ABC):
    """Turns readings into the antigens presenting (Table 1) and the dominant one.

    ``antigens`` names antigen 0..L-1; ``priorities`` ranks them (higher is more
    urgent); ``stall_antigens`` are those that mean the robot is stalled, which the
    episode loop uses to count stalls (sigma).
    """

    name: ClassVar[str] = ""
    antigens: ClassVar[tuple[str, ...]] = ()
    priorities: ClassVar[tuple[int, ...]] = ()
    stall_antigens: ClassVar[frozenset[int]] = frozenset()

    def reset(self) -> None:
        """Called at the start of every episode."""

    @abstractmethod
    def detect(self, readings: Readings) -> Presentation:
        """Called once per iteration with the readings taken at its start.

        Return the presenting antigens and the dominant one; at least one antigen
        must always present (use :meth:`Presentation.by_priority`).
        """


class Antibody(ABC):
    """A behaviour: the action component of an antibody (Table 2).

    ``needs`` names the sensors whose fresh readings :meth:`command` uses at every
    physics step (a reactive behaviour such as 'wander max'); fixed-speed
    behaviours need none and are read once per iteration.
    """

    name: ClassVar[str] = ""
    needs: ClassVar[tuple[str, ...]] = ()

    def start(self, readings: Readings) -> None:
        """Called when the antibody is chosen, before its first command."""

    def nominal_action(self) -> tuple[float | None, float | None]:
        """The (angular deg/s, linear m/s) speeds of Table 2; None where the speed varies.

        ``arbiter analyze`` compares antibodies' actions by these; the default is unknown.
        """
        return None, None

    @abstractmethod
    def command(self, readings: Readings) -> tuple[float, float]:
        """Called at every physics step while the antibody runs.

        Return ``(v, omega)``: linear speed in m/s and angular speed in rad/s
        (counter-clockwise positive).
        """


class Arbiter(ABC):
    """Chooses which antibody runs, given the network and the presenting antigens.

    ``uses_concentrations`` says whether the arbiter maintains the network's
    concentrations (the idiotypic one does), so that reports know whether the
    concentration trace means anything; ``baseline`` marks a reference policy that
    ``best: all`` never picks.

    An arbiter implements :meth:`choose`, which the episode calls with the iteration's
    :class:`~arbiter_core.immune.Match` (the checked presentation, S1 and alpha);
    :meth:`select` is how anyone else asks it for a choice given a plain presentation.
    An arbiter written against the older interface, implementing
    ``select(network, presentation, rng)`` itself, keeps working: it is adapted, with a
    :class:`DeprecationWarning` when its class is defined.
    """

    name: ClassVar[str] = ""
    uses_concentrations: ClassVar[bool] = False
    #: A baseline (a fixed policy, say) is reported beside the systems but is no
    #: competitor: a stage's ``best: all`` leaves it out unless it is named.
    baseline: ClassVar[bool] = False
    #: The per-run figures this arbiter's runs report (:class:`~arbiter_core.figures.RunFigure`):
    #: each becomes a field of every run record of an experiment that has this arbiter, and
    #: a column of its tables, under the figure's heading.
    figures: ClassVar[tuple[RunFigure, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "select" in vars(cls) and "choose" not in vars(cls):
            adapt_select(cls)

    def reset(self, network: ImmuneNetwork, rng: np.random.Generator | None = None) -> None:
        """Called at the start of every episode; forget any per-episode state."""

    @abstractmethod
    def choose(self, network: ImmuneNetwork, match: Match,
               rng: np.random.Generator | None = None) -> Selection:
        """Called once per iteration. ``match`` is the iteration's presentation, checked
        against the network, with S1 and alpha (Eq. 6; ``match.presentation``,
        ``match.S1``, ``match.alpha``). Return a :class:`~arbiter_core.Selection` of
        ``match.alpha`` and the antibody chosen to run. ``network.last_tau`` holds the RL
        score of the previous iteration (None on the first). May update
        ``network.concentrations`` in place; must not change the paratope (that is the
        reinforcer's job).

        ``rng`` is the run's generator (the episode loop always passes it). An arbiter
        that draws from it raises :class:`~arbiter_core.errors.ArbiterInputError` when it is None; one that
        draws nothing (the idiotypic arbiter) accepts None. There is no hidden
        default generator: it would make a run's choices unrepeatable."""

    def select(self, network: ImmuneNetwork, presentation: Presentation,
               rng: np.random.Generator | None = None) -> Selection:
        """The choice for a plain ``presentation``: checks it and computes S1 and alpha
        (:func:`~arbiter_core.immune.matching`), then :meth:`choose`. For embedding an
        arbiter and for tests; an arbiter implements :meth:`choose`."""
        return native_choose(type(self))(self, network, matching(network, presentation), rng)

    def statistics(self) -> Mapping[str, float | None]:
        """Called once when the episode ends. Return per-episode figures of the
        arbiter's own (name -> finite float, or None where undefined); the episode
        keeps them as ``EpisodeResult.arbiter_statistics`` and an experiment writes
        them into the run's record; declare each in :attr:`figures` to give it a heading
        and a field in every record of the experiment. The idiotypic arbiter reports
        ``concentration_memory``. Default: none."""
        return {}


#: Marks the :meth:`Arbiter.choose` made for an arbiter that implements only the older ``select``.
ADAPTED = "__arbiter_adapted_select__"


def adapt_select(cls: type[Arbiter]) -> None:
    """Give ``cls``, which implements ``select(network, presentation, rng)`` as arbiters did
    before :meth:`Arbiter.choose`, a ``choose`` that calls that ``select`` with the match's
    presentation, and warn that the form is deprecated."""
    warnings.warn(f"{cls.__module__}.{cls.__qualname__} implements Arbiter.select(network, presentation, rng), "
                  f"which is deprecated: implement choose(network, match, rng) instead; it is given the "
                  f"checked presentation with S1 and alpha (match.presentation, match.S1, match.alpha)",
                  DeprecationWarning, stacklevel=4)
    select = vars(cls)["select"]

    def choose(self: Arbiter, network: ImmuneNetwork, match: Match,
               rng: np.random.Generator | None = None) -> Selection:
        return select(self, network, match.presentation, rng)

    choose.__doc__ = f"Calls {cls.__qualname__}.select with the match's presentation (the older interface)."
    setattr(choose, ADAPTED, True)
    cls.choose = choose


def native_choose(cls: type[Arbiter]) -> Any:
    """The :meth:`Arbiter.choose` of ``cls`` that is its own (not one adapting its ``select``,
    so that an older ``select`` calling ``super().select`` reaches the choice it extends)."""
    return next(vars(klass)["choose"] for klass in cls.__mro__     # Arbiter's own ends the search
                if "choose" in vars(klass) and not getattr(vars(klass)["choose"], ADAPTED, False))


@dataclass(frozen=True, slots=True)
class IterationOutcome:
    """What happened while the chosen antibody ran, for the reinforcer."""

    chosen: int
    collided: bool
    doors_crossed: int
    distance: float
    duration: float


class Reinforcer(ABC):
    """Scores the result of an iteration's action (the tau of Eq. 14)."""

    name: ClassVar[str] = ""

    def reset(self) -> None:
        """Called at the start of every episode."""

    @abstractmethod
    def score(self, before: Readings, after: Readings, presentation: Presentation,
              outcome: IterationOutcome) -> float:
        """Called at the end of every iteration. ``before`` are the readings the
        antigens were detected from, ``after`` those taken when the action ended.
        Return tau: positive for success, negative for failure."""


@dataclass(frozen=True)
class RobotSpec:
    """A robot: which registered sensors, detector, antibodies and reinforcer make it.

    ``antibodies`` is ordered: its index is the antibody index i of P[i, j].
    ``delta`` is the iteration length (s): how long a chosen antibody runs before
    its result is scored. ``optional`` maps each sensor the robot can run without
    (a camera it may lack, say) to the antigens that then never present; an episode's
    ``absent`` sensors must be among them, and the robot's detector, antibodies and
    reinforcer must work with those readings missing.
    ``fused`` optionally builds the robot's part of a compiled
    episode (:mod:`arbiter_core.fused`); without one the robot runs on the plugin path.
    """

    name: str
    sensors: tuple[str, ...]
    detector: str
    antibodies: tuple[str, ...]
    reinforcer: str
    radius: float = 0.25
    delta: float = 0.5
    description: str = ""
    optional: Mapping[str, tuple[str, ...]] = field(default_factory=dict, hash=False)
    fused: Any = None
