"""The idiotypic arbiter: alpha by Eq. 6, then the network step of Eqs. 7-13 picks beta."""
from __future__ import annotations

from typing import Any

import numpy as np

from arbiter_core import Arbiter, ArbiterInputError, ImmuneNetwork, Selection
from arbiter_core.figures import RunFigure
from arbiter_core.immune import STIMULATIONS, Match, idiotypic_choice, network_terms, stimulation_code
from arbiter_core.validation import check_choice, check_number


#: Largest accepted b: beyond it b * Sg can overflow a float (the paper's optimum is 40-160).
MAX_B = 1e100
#: Largest accepted total: S2 and S3 grow with its square, so beyond it they can overflow.
MAX_TOTAL = 1e100


class IdiotypicArbiter(Arbiter):
    """Idiotypic network arbitration (I_D): the antibody of highest concentration runs.

    Parameters: ``b`` the rate constant (default 80), ``k1`` the suppression weight
    (0.65), ``k2`` the death rate (0.05), the values the paper uses; ``step`` the
    step h of Eq. 11, C(t+1) = C(t) + h (b Sg - k2 C), in (0, 1] (default 1, Eq. 11
    as printed); ``total`` the sum the concentrations are scaled to after Eq. 13
    (default None: N, the number of antibodies; 1 is Eq. 13 literally), and the sum
    they start from, in equal shares (1.00 each by default); ``stimulation`` the reading
    of Eq. 8: ``complement`` (default, as printed: alpha's idiotope against 1 - P[i, p]) or
    ``paratope`` (against P[i, p], the idiotope matched to the paratope directly).

    :meth:`statistics` reports ``concentration_memory``: the mean over the
    episode's steps of :attr:`~arbiter_core.immune.IdiotypicStep.memory`, the share
    of the new concentrations carried over from the previous ones.
    """

    name = "idiotypic"
    uses_concentrations = True
    #: The idiotypic difference rate (chosen != alpha, Section 2) overall, in stall and in free
    #: iterations, and the concentration memory :meth:`statistics` reports.
    figures = (RunFigure("idiotypic_difference", "Idiotypic diff.", source="mu_rate"),
               RunFigure("idiotypic_difference_stall", "Idiotypic diff. in stalls", source="difference_rate_stall"),
               RunFigure("idiotypic_difference_free", "Idiotypic diff. free", source="difference_rate_free"),
               RunFigure("concentration_memory", "Conc. memory"))

    def __init__(self, b: float = 80.0, k1: float = 0.65, k2: float = 0.05, step: float = 1.0,
                 total: float | None = None, stimulation: str = "complement"):
        self.b = check_number("b", b)
        self.k1 = check_number("k1", k1)
        self.k2 = check_number("k2", k2)
        self.step = check_number("step", step)
        self.total = None if total is None else check_number("total", total)
        self.stimulation = check_choice("stimulation", stimulation, STIMULATIONS)
        if not 0 < self.b <= MAX_B:
            raise ArbiterInputError(f"b: expected a number in (0, {MAX_B:g}], got {b!r}")
        if self.k1 < 0:
            raise ArbiterInputError(f"k1: expected a number >= 0, got {k1!r}")
        if not 0 <= self.k2 < 1:
            raise ArbiterInputError(f"k2: expected a number in [0, 1), got {k2!r}")
        if not 0 < self.step <= 1:
            raise ArbiterInputError(f"step: expected a number in (0, 1], got {step!r}")
        if self.total is not None and not 0 < self.total <= MAX_TOTAL:
            raise ArbiterInputError(
                f"total: expected a number in (0, {MAX_TOTAL:g}] or null (N), got {total!r}")
        self._memory_sum = 0.0
        self._steps = 0

    def reset(self, network: ImmuneNetwork, rng: np.random.Generator | None = None) -> None:
        """All concentrations begin equal, summing to ``total``: 1.00 each by default (Section 3)."""
        network.concentrations = self.start_concentrations(network.n_antibodies)
        self._memory_sum = 0.0
        self._steps = 0

    def choose(self, network: ImmuneNetwork, match: Match,
               rng: np.random.Generator | None = None) -> Selection:
        """Eqs. 6-13: update the concentrations in place and choose beta.

        The choice is deterministic, so ``rng`` is optional and never drawn from.
        """
        step = idiotypic_choice(network, match, self.b, self.k1, self.k2, h=self.step, total=self.total,
                                stimulation=self.stimulation)
        network.concentrations = step.concentrations
        self._memory_sum += step.memory
        self._steps += 1
        return Selection(step.alpha, step.beta)

    def start_concentrations(self, n: int) -> np.ndarray:
        """The concentrations :meth:`reset` starts an episode of ``n`` antibodies from."""
        return np.ones(n) if self.total is None else np.full(n, self.total / n)

    def global_match(self, paratope: np.ndarray, idiotope: np.ndarray, concentrations: np.ndarray,
                     S1: np.ndarray, alpha: int) -> dict[str, np.ndarray]:
        """S2, S3 and Sg (Eqs. 7-9) of one step with this arbiter's ``k1`` and ``stimulation``,
        given S1, alpha and the concentrations before the step: what ``arbiter analyze``
        recomputes from a trace (:func:`arbiter_core.immune.network_terms`)."""
        out = np.empty((3, len(S1)))
        network_terms(np.asarray(paratope, float), np.asarray(idiotope, float), np.asarray(concentrations, float),
                      np.asarray(S1, float), int(alpha), self.k1, stimulation_code(self.stimulation), out)
        return {"S2": out[0], "S3": out[1], "Sg": out[2]}

    def fused(self, network: ImmuneNetwork) -> Any:
        """This arbiter's part of a compiled episode (:mod:`arbiter_core.fused`); None for a
        subclass, whose selection the compiled part may not share."""
        if type(self) is not IdiotypicArbiter:
            return None
        from .fused import arbiter_part
        return arbiter_part(self, *network.paratope.shape)

    def statistics(self) -> dict[str, float | None]:
        """``concentration_memory``: the mean carried share of this episode's steps (None before any)."""
        return {"concentration_memory": self._memory_sum / self._steps if self._steps else None}
