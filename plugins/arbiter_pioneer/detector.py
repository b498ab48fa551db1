"""The eight antigens of Table 1, detected from the Pioneer's laser, rear sonars, odometry and camera."""
from __future__ import annotations

from arbiter_core.robotkit.antigens import ANTIGENS, PRIORITIES, Table1Detector

__all__ = ["ANTIGENS", "PRIORITIES", "PioneerDetector"]


class PioneerDetector(Table1Detector):
    """Table 1's antigens from the Pioneer's ``laser``, rear ``sonar`` (E_av), ``odometry``
    and ``camera``, with the paper's thresholds: objects within 0.55 m, Z_av 0.45 m, a
    stall under 0.01 m per iteration, blocked behind under 0.35 m (E_av). Its parameters
    are :class:`~arbiter_core.robotkit.antigens.Table1Detector`'s."""

    name = "pioneer-antigens"
