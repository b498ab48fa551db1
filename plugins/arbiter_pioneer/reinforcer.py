"""The Pioneer's RL scores, tau of Eq. 14 (our specification: the paper defers to [3])."""
from __future__ import annotations

from arbiter_core.robotkit.reinforcer import Table1Reinforcer

__all__ = ["PioneerReinforcer"]


class PioneerReinforcer(Table1Reinforcer):
    """Success or failure of an iteration's action, judged by its dominant antigen, with the
    Pioneer's distances: open-space success after 0.75 m forward, a stall under 0.01 m,
    a margin of 0.05 m, objects within 0.55 m. The defaults are the reading chosen by the
    readings study (examples/rl-readings.yaml, docs/assumptions.md). Its parameters and
    rules are :class:`~arbiter_core.robotkit.reinforcer.Table1Reinforcer`'s."""

    name = "pioneer-rl"
