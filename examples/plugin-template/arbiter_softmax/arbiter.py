"""A softmax arbiter: antibody i runs with probability proportional to exp(S1_i / temperature)."""
from __future__ import annotations

import math

import numpy as np

from arbiter_core import Arbiter, ArbiterInputError, ImmuneNetwork, Match, Presentation, Selection
from arbiter_core import strength_of_match


class SoftmaxArbiter(Arbiter):
    """Softmax over S1 (Eq. 6): a stochastic choice weighted by each antibody's match.

    Antibody i is chosen with probability exp(S1_i / T) / sum_j exp(S1_j / T), where
    S1 is the strength of match of Eq. 6 and T the ``temperature`` (default 0.1).
    A small T approaches the greedy choice of alpha; a large one, a uniform draw.
    alpha is still the argmax of S1 (lowest index on ties), so reports count a
    "mu" selection whenever the draw picks another antibody.
    """

    name = "softmax"
    uses_concentrations = False   # it never touches network.concentrations

    def __init__(self, temperature: float = 0.1):
        try:
            t = float(temperature)
        except (TypeError, ValueError):
            raise ArbiterInputError(f"temperature: expected a number, got {temperature!r}") from None
        if not (math.isfinite(t) and t > 0):
            raise ArbiterInputError(f"temperature: expected a finite number > 0, got {temperature!r}")
        self.temperature = t

    def probabilities(self, network: ImmuneNetwork, presentation: Presentation) -> np.ndarray:
        """The probability of choosing each antibody for ``presentation``."""
        return self._softmax(strength_of_match(network.paratope, presentation))

    def _softmax(self, s1: np.ndarray) -> np.ndarray:
        p = np.exp((s1 - s1.max()) / self.temperature)   # shifted by the max: no overflow
        return p / p.sum()

    def choose(self, network: ImmuneNetwork, match: Match, rng: np.random.Generator) -> Selection:
        """Called once per iteration with the checked presentation, its S1 and alpha (Eq. 6)."""
        p = self._softmax(match.S1)
        chosen = int(rng.choice(len(p), p=p))
        return Selection(match.alpha, chosen)
