"""The Pioneer's sixteen antibodies: Table 2 as printed, M = 2.0 m/s (Table 2's footnote)."""
from __future__ import annotations

from arbiter_core.robotkit.antibodies import (PAPER_MAX_SPEED, REVERSE_ANTIBODIES, TABLE2, table2_antibodies,
                                              turn_law)

#: Maximum speed permitted, M (m/s).
MAX_SPEED = PAPER_MAX_SPEED

#: The antibody classes in Table 2 order (index i = row i = paratope row i).
ANTIBODIES = table2_antibodies(__name__, max_speed=MAX_SPEED, robot="Pioneer 3-DX")
(ReverseSpin1, SlowRight15, SlowLeft15, FastCentre, FastLeft15, FastRight15, SlowRight35, SlowLeft35,
 FastLeft35, FastRight35, ReverseSpin2, WanderMax, WanderMin, TrackBlobs, Reverse1, Reverse2) = ANTIBODIES

__all__ = ["ANTIBODIES", "MAX_SPEED", "REVERSE_ANTIBODIES", "TABLE2", "turn_law", *(c.__name__ for c in ANTIBODIES)]
