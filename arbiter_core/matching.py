"""What an arbiter is given each iteration: the presentation checked against the network,
with every antibody's strength of match S1 and alpha (Eq. 6), computed once.

The episode loop builds the :class:`Match` of every iteration with :func:`matching` and
hands it to :meth:`arbiter_core.Arbiter.choose`; no arbiter checks the presentation or
takes Eq. 6's argmax again.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .immune import strength_of_match
from .network import ImmuneNetwork, Presentation


@dataclass(frozen=True, slots=True, eq=False)
class Match:
    """One iteration's presentation and its match to the antibodies.

    ``presentation`` has every antigen index in 0..L-1 (checked); ``S1`` is Eq. 6 for
    every antibody (a read-only array); ``alpha`` the antibody of best match, the lowest
    index on ties (Eq. 6).
    """

    presentation: Presentation
    S1: np.ndarray
    alpha: int

    @property
    def dominant(self) -> int:
        """The dominant antigen d (the presenting one of highest priority)."""
        return self.presentation.dominant

    @property
    def presenting(self) -> frozenset[int]:
        """The presenting antigens."""
        return self.presentation.presenting


def matching(network: ImmuneNetwork, presentation: Presentation) -> Match:
    """``presentation`` checked against ``network`` (:meth:`Presentation.validate`), with
    S1 and alpha (Eq. 6): the :class:`Match` an arbiter chooses from."""
    presentation.validate(network.n_antigens)
    S1 = strength_of_match(network.paratope, presentation)
    S1.setflags(write=False)
    return Match(presentation, S1, int(S1.argmax()))
