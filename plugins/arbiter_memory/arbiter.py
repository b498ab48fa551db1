"""A probabilistic arbiter with the four features the paper's Section 6 asks for.

Alpha is the antibody of best match S1 (Eq. 6). Each iteration:

1. ``memory``: a use-memory m_i, m <- (1 - ``decay``) m, then m_chosen += 1;
2. ``weighted``: an alternative to alpha is drawn with probability proportional to
   exp((w z(S1_i) + (1 - w) s z(m_i)) / ``temperature``) over the antibodies other
   than alpha, z standardising over those antibodies and s = +1 when
   ``recency`` is ``"prefer"`` (recent use is a reason to choose), -1 for ``"avoid"``;
   without ``memory`` the exponent is z(S1_i) / ``temperature``; without
   ``weighted`` the draw is uniform;
3. ``rates``: the alternative is taken with probability ``mu_stall`` when a stall
   antigen (``stall_antigens``) presents and ``mu_free`` otherwise; without
   ``rates`` with the single probability ``mu``;
4. ``similar``: each alternative's weight is also multiplied by
   exp(-``similar`` d_i / mean(d)), d_i the distance of its ``similarity`` row
   (``"idiotope"``, Table 3, or ``"paratope"``) to alpha's; 0 turns it off.

The defaults come from ``arbiter analyze`` on the paper protocol (I_D in M1); see
docs/assumptions.md. With every feature off (and ``mu`` 0) it runs alpha always.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from arbiter_core import Arbiter, ImmuneNetwork, Presentation, Selection
from arbiter_core.immune import Match
from arbiter_core.validation import check_antigen_indices, check_choice, check_flag, check_number

#: I_D's difference rate in stall iterations in M1 (50 of 144), `arbiter analyze` on examples/paper.yaml.
MU_STALL = 0.347
#: I_D's difference rate in free iterations in M1 (1748 of 30724), the same analysis.
MU_FREE = 0.057
#: The memory's decay per iteration: I_D's death rate k2 (Eq. 11), which decays concentrations.
DECAY = 0.05
#: The weight of S1 against memory and the temperature: `arbiter analyze`'s choice fit to
#: I_D's 1798 alternatives in M1 (maximum likelihood; recent use a reason to prefer).
W, TEMPERATURE = 0.8, 0.4
#: Feature 4's factor on the idiotope distance: the fit prefers 0 given S1 and memory (mean
#: log-likelihood -0.545 at 0, -0.558 at 0.5); 0.5 keeps the feature present for the ablation.
SIMILAR = 0.5
RECENCY = ("prefer", "avoid")
SIMILARITY = ("idiotope", "paratope")
DEFAULT_STALL_ANTIGENS = (5, 6)


def standardize(x: np.ndarray) -> np.ndarray:
    """``x`` standardised, (x - mean) / sd (population sd); zeros where ``x`` is constant
    (all equal, or sd at most 1e-12)."""
    x = np.asarray(x, dtype=float)
    sd = x.std()
    return (x - x.mean()) / sd if sd > 1e-12 and np.ptp(x) > 0 else np.zeros_like(x)


def choice_features(S1: np.ndarray, memory: np.ndarray, rows: np.ndarray,
                    alpha: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What the draw of an alternative to ``alpha`` weighs, for every other antibody in index
    order: z(S1) (feature 2), z(memory) (features 1-2) and the Euclidean distance of each
    one's row of ``rows`` to alpha's (feature 4; the idiotope or the paratope)."""
    others = np.delete(np.arange(len(S1)), alpha)
    return (standardize(S1[others]), standardize(memory[others]),
            np.linalg.norm(rows[others] - rows[alpha], axis=1))


def choice_logits(zS: np.ndarray, zM: np.ndarray, d: np.ndarray, scale: float, *, w: float,
                  temperature: float, recency_sign: float, similar: float) -> np.ndarray:
    """Features 2 and 4: the log-weight of each candidate alternative,
    (w z(S1) + (1 - w) s z(m)) / temperature - similar d / scale (scale: mean d).
    The arbiter draws by it; ``arbiter analyze`` fits its parameters to a system's choices."""
    return (w * zS + (1.0 - w) * recency_sign * zM) / temperature - similar * d / scale


class MemoryArbiter(Arbiter):
    """Alpha by S1 (Eq. 6), or an alternative drawn by S1, use-memory and similarity.

    Parameters: ``memory``, ``weighted``, ``rates`` (features 1-3, true/false),
    ``similar`` (feature 4, a factor >= 0; 0 is off), ``decay``, ``w``,
    ``temperature``, ``recency``, ``mu_stall``, ``mu_free``, ``mu``, ``similarity``,
    ``stall_antigens``; see the module docstring.

    The choice rule is the class's own, for ``arbiter analyze`` to fit to another system's
    alternatives: :attr:`choice_features` and :attr:`choice_logits`.
    """

    name = "memory"
    uses_concentrations = False
    #: The draw's features of the alternatives to alpha (:func:`choice_features`).
    choice_features = staticmethod(choice_features)
    #: The draw's log-weights of those alternatives (:func:`choice_logits`).
    choice_logits = staticmethod(choice_logits)

    def __init__(self, memory: bool = True, weighted: bool = True, rates: bool = True,
                 similar: float = SIMILAR, decay: float = DECAY, w: float = W, temperature: float = TEMPERATURE,
                 recency: str = "prefer", mu_stall: float = MU_STALL, mu_free: float = MU_FREE,
                 mu: float = 0.0, similarity: str = "idiotope",
                 stall_antigens: Sequence[int] = DEFAULT_STALL_ANTIGENS):
        self.memory = check_flag("memory", memory)
        self.weighted = check_flag("weighted", weighted)
        self.rates = check_flag("rates", rates)
        self.similar = check_number("similar", similar, low=0.0)
        self.decay = check_number("decay", decay, low=0.0, high=1.0)
        self.w = check_number("w", w, low=0.0, high=1.0)
        self.temperature = check_number("temperature", temperature, low=0.0, strict_low=True)
        self.recency = check_choice("recency", recency, RECENCY)
        self.mu_stall = check_number("mu_stall", mu_stall, low=0.0, high=1.0)
        self.mu_free = check_number("mu_free", mu_free, low=0.0, high=1.0)
        self.mu = check_number("mu", mu, low=0.0, high=1.0)
        self.similarity = check_choice("similarity", similarity, SIMILARITY)
        self.stall_antigens = check_antigen_indices("stall_antigens", stall_antigens)
        self.m = np.zeros(0)

    def reset(self, network: ImmuneNetwork, rng: np.random.Generator) -> None:
        """The use-memory starts empty."""
        self.m = np.zeros(network.n_antibodies)

    def rate(self, presentation: Presentation) -> float:
        """Feature 3: the probability of taking an alternative in this presentation."""
        if not self.rates:
            return self.mu
        stalled = not self.stall_antigens.isdisjoint(presentation.presenting)
        return self.mu_stall if stalled else self.mu_free

    def alternative_probabilities(self, network: ImmuneNetwork, S1: np.ndarray, alpha: int) -> np.ndarray:
        """Features 2 and 4: each antibody's probability of being the alternative (0 for alpha)."""
        others = np.delete(np.arange(len(S1)), alpha)
        out = np.zeros(len(S1))
        out[others] = self._weights(network, S1, alpha, others)
        return out

    def _weights(self, network: ImmuneNetwork, S1: np.ndarray, alpha: int, others: np.ndarray) -> np.ndarray:
        none = np.zeros(len(others))
        rows = network.idiotope if self.similarity == "idiotope" else network.paratope
        zS, zM, dist = choice_features(S1, self.m, rows, alpha)
        zS = zS if self.weighted else none
        zM = zM if self.weighted and self.memory else none
        d, scale, similar = none, 1.0, 0.0
        if self.similar > 0 and dist.mean() > 0:
            d, scale, similar = dist, dist.mean(), self.similar
        logit = choice_logits(zS, zM, d, scale, w=self.w if self.memory else 1.0,
                              temperature=self.temperature if self.weighted else 1.0,
                              recency_sign=1.0 if self.recency == "prefer" else -1.0, similar=similar)
        p = np.exp(logit - logit.max())
        return p / p.sum()

    def choose(self, network: ImmuneNetwork, match: Match, rng: np.random.Generator) -> Selection:
        """Alpha (Eq. 6), or with probability ``rate`` an alternative drawn by
        :meth:`alternative_probabilities`; then the use-memory is updated."""
        S1, alpha = match.S1, match.alpha
        chosen = alpha
        mu = self.rate(match.presentation)
        if len(S1) > 1 and mu > 0 and rng.random() < mu:
            others = np.delete(np.arange(len(S1)), alpha)
            cum = np.cumsum(self._weights(network, S1, alpha, others))
            k = int(np.searchsorted(cum, rng.random() * cum[-1], side="right"))
            chosen = int(others[min(k, len(others) - 1)])
        if self.memory:
            self.m *= 1.0 - self.decay
            self.m[chosen] += 1.0
        return Selection(alpha, chosen)
