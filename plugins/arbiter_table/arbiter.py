"""A fixed antigen -> antibody policy with no learning: a baseline, not a competitor.

Each iteration runs the antibody the table names for the dominant antigen; an entry
that is a list alternates by the iteration: at iteration k (from 0 at reset) it runs
``antibodies[k mod len]``, so consecutive stalled iterations alternate reverse 1 and 2,
exactly as ``benchmarks/hand_policy.py`` does. The paratope is never
read for the choice, so reinforcement (Eq. 14) changes nothing: what the robot does
is what the robot, its antibodies and the maze allow a sensible fixed rule to do.
Alpha is still the antibody of best match S1 (Eq. 6), so ``mu_rate`` says how often
the table overrode it. An antigen the table does not name runs alpha; with no
``policy`` at all the table is empty (alpha always, robot-agnostic, which is what the
conformance kit checks on networks of any size). :data:`HAND_POLICY` is the Pioneer's.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from arbiter_core import Arbiter, ArbiterInputError, ImmuneNetwork, Selection
from arbiter_core.immune import Match
from arbiter_core.validation import check_integer

#: The Pioneer hand policy (``benchmarks/hand_policy.py``): object left -> slow right 35 (6),
#: centre -> reverse spin 1 (0), right -> slow left 35 (7), open -> wander max (11),
#: close -> wander min (12), stalled -> reverse 1 / reverse 2 alternating (14, 15),
#: blocked behind -> fast centre (3), marker -> track blobs (13).
HAND_POLICY: dict[int, Any] = {0: 6, 1: 0, 2: 7, 3: 11, 4: 12, 5: [14, 15], 6: 3, 7: 13}


def parse_policy(policy: Any) -> dict[int, tuple[int, ...]]:
    """``{antigen: antibody or [antibody, ...]}`` -> antigen -> the antibodies it cycles through."""
    if not isinstance(policy, Mapping):
        raise ArbiterInputError(f"policy: expected a mapping of antigen -> antibody (or a list to alternate), "
                                f"got {policy!r}")
    out: dict[int, tuple[int, ...]] = {}
    for key, value in policy.items():
        antigen = check_integer(f"policy key {key!r}", key, low=0)
        values = value if isinstance(value, (list, tuple)) else [value]
        if not values:
            raise ArbiterInputError(f"policy.{antigen}: expected an antibody or a non-empty list of antibodies")
        out[antigen] = tuple(check_integer(f"policy.{antigen}", v, low=0) for v in values)
    return out


class TableArbiter(Arbiter):
    """The antibody ``policy`` names for the dominant antigen (see the module docstring).

    ``policy``: antigen index -> antibody index, or a list of antibody indices run in turn
    (default: empty; :data:`HAND_POLICY` is the Pioneer hand policy). An index beyond the
    network is an input error at reset.
    """

    name = "table"
    baseline = True

    def __init__(self, policy: Any = None):
        self.policy = parse_policy({} if policy is None else policy)
        self._iteration = 0

    def reset(self, network: ImmuneNetwork, rng: np.random.Generator | None = None) -> None:
        N, L = network.paratope.shape
        for antigen, antibodies in self.policy.items():
            if antigen >= L:
                raise ArbiterInputError(f"policy: antigen {antigen} out of range, the network has {L} (0..{L - 1})")
            for i in antibodies:
                if i >= N:
                    raise ArbiterInputError(f"policy.{antigen}: antibody {i} out of range, the network has "
                                            f"{N} (0..{N - 1})")
        self._iteration = 0

    def choose(self, network: ImmuneNetwork, match: Match,
               rng: np.random.Generator | None = None) -> Selection:
        """The policy's antibody for the dominant antigen (its k-th in turn at iteration k),
        or alpha for an antigen the policy does not name."""
        alpha = match.alpha
        k = self._iteration
        self._iteration += 1
        antibodies = self.policy.get(match.dominant)
        if antibodies is None:
            return Selection(alpha, alpha)
        return Selection(alpha, antibodies[k % len(antibodies)])

    def fused(self, network: ImmuneNetwork) -> Any:
        """This arbiter's part of a compiled episode (:mod:`arbiter_core.fused`); None for a subclass."""
        if type(self) is not TableArbiter:
            return None
        from .fused import arbiter_part
        return arbiter_part(self, *network.paratope.shape)
