"""The idiotypic arbiter: alpha by Eq. 6, then the network step of Eqs. 7-13 picks beta."""
from __future__ import annotations

import numpy as np

from arbiter_core import Arbiter, ArbiterInputError, ImmuneNetwork, Presentation, Selection
from arbiter_core.immune import check_presentation, idiotypic_step
from arbiter_core.validation import check_number


#: Largest accepted b: beyond it b * Sg can overflow a float (the paper's optimum is 40-160).
MAX_B = 1e100


class IdiotypicArbiter(Arbiter):
    """Idiotypic network arbitration (I_D): the antibody of highest concentration runs.

    Parameters: ``b`` the rate constant (default 80), ``k1`` the suppression weight
    (0.65), ``k2`` the death rate (0.05), the values the paper uses.
    """

    name = "idiotypic"
    uses_concentrations = True

    def __init__(self, b: float = 80.0, k1: float = 0.65, k2: float = 0.05):
        self.b = check_number("b", b)
        self.k1 = check_number("k1", k1)
        self.k2 = check_number("k2", k2)
        if not 0 < self.b <= MAX_B:
            raise ArbiterInputError(f"b: expected a number in (0, {MAX_B:g}], got {b!r}")
        if self.k1 < 0:
            raise ArbiterInputError(f"k1: expected a number >= 0, got {k1!r}")
        if not 0 <= self.k2 < 1:
            raise ArbiterInputError(f"k2: expected a number in [0, 1), got {k2!r}")

    def reset(self, network: ImmuneNetwork, rng: np.random.Generator | None = None) -> None:
        """All concentrations begin at 1.00 (Section 3)."""
        network.concentrations = np.ones(network.n_antibodies)

    def select(self, network: ImmuneNetwork, presentation: Presentation,
               rng: np.random.Generator | None = None) -> Selection:
        """Eqs. 6-13: update the concentrations in place and choose beta.

        The choice is deterministic, so ``rng`` is optional and never drawn from.
        """
        check_presentation(network, presentation)
        step = idiotypic_step(network, presentation, self.b, self.k1, self.k2)
        network.concentrations = step.concentrations
        return Selection(step.alpha, step.beta)
