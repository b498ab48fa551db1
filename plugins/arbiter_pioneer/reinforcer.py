"""The RL scores tau of Eq. 14 for the Pioneer (our specification: the paper defers to [3])."""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from arbiter_core import ArbiterInputError, IterationOutcome, Presentation, Readings, Reinforcer
from arbiter_core.validation import check_number, require_reading

from .antibodies import REVERSE_ANTIBODIES
from .detector import (BLOCKED_BEHIND, CLOSE, MARKER, OBJECT_CENTRE, OBJECT_LEFT, OBJECT_RIGHT, OPEN,
                       STALLED)


class PioneerReinforcer(Reinforcer):
    """Success or failure of an iteration's action, judged by its dominant antigen.

    Success: 0-2 (object left/centre/right) Z_min grew; 3 (open space) the robot moved
    forward at least ``forward_distance`` (0.25 m), i.e. travelled that far with an
    antibody that does not drive backwards (``reverse_antibodies``, default Table 2's
    0, 10, 14, 15); 4 (Z_av low) Z_av grew; 5, 6 (stalled, blocked behind) the robot is
    no longer stalled: it travelled at least ``stall_distance`` (0.01 m); 7 (marker) a
    door was crossed, or the same marker is still in view and its apparent size grew
    or its bearing moved toward the centre.

    "Grew" means by more than ``min_growth`` (m or px, default 0: strictly larger).
    tau = ``success`` (+0.1) on success, ``failure`` (-0.1) on failure; a collision
    during the iteration multiplies the failure score by ``collision_factor`` (2), and
    with ``collision_fails`` (default True) a collision makes the iteration a failure
    whatever the rule says (a crash is never rewarded).
    """

    name = "pioneer-rl"

    def __init__(self, success: float = 0.1, failure: float = -0.1, collision_factor: float = 2.0,
                 collision_fails: bool = True, forward_distance: float = 0.25,
                 stall_distance: float = 0.01, min_growth: float = 0.0,
                 reverse_antibodies: Iterable[int] = REVERSE_ANTIBODIES,
                 laser: str = "laser", odometry: str = "odometry", camera: str = "camera"):
        self.success = check_number("success", success)
        self.failure = check_number("failure", failure)
        self.collision_factor = check_number("collision_factor", collision_factor, low=0.0)
        self.collision_fails = bool(collision_fails)
        self.forward_distance = check_number("forward_distance", forward_distance, low=0.0)
        self.stall_distance = check_number("stall_distance", stall_distance, low=0.0)
        self.min_growth = check_number("min_growth", min_growth, low=0.0)
        try:
            self.reverse_antibodies = frozenset(int(i) for i in reverse_antibodies)
        except (TypeError, ValueError):
            raise ArbiterInputError(
                f"reverse_antibodies: expected antibody indices, got {reverse_antibodies!r}") from None
        self.laser, self.odometry, self.camera = laser, odometry, camera

    def _get(self, readings: Readings, name: str) -> Any:
        return require_reading(readings, name, f"reinforcer {self.name!r}")

    def _distance(self, before: Readings, after: Readings, outcome: IterationOutcome) -> float:
        b, a = before.get(self.odometry), after.get(self.odometry)
        if a is not None and b is not None:
            return a.total - b.total
        return outcome.distance

    def succeeded(self, before: Readings, after: Readings, presentation: Presentation,
                  outcome: IterationOutcome) -> bool:
        """Whether the action succeeded by the rule of the dominant antigen (collisions aside)."""
        d = presentation.dominant
        g = self.min_growth
        if d in (OBJECT_LEFT, OBJECT_CENTRE, OBJECT_RIGHT):
            return self._get(after, self.laser).z_min > self._get(before, self.laser).z_min + g
        if d == OPEN:
            return (outcome.chosen not in self.reverse_antibodies
                    and self._distance(before, after, outcome) >= self.forward_distance)
        if d == CLOSE:
            return self._get(after, self.laser).z_av > self._get(before, self.laser).z_av + g
        if d in (STALLED, BLOCKED_BEHIND):
            return self._distance(before, after, outcome) >= self.stall_distance
        if d == MARKER:
            if outcome.doors_crossed > 0:
                return True
            was = self._get(before, self.camera).primary
            if was is None:
                return False
            now = self._get(after, self.camera).find(was.marker)
            return now is not None and (now.area > was.area + g or abs(now.bearing) < abs(was.bearing))
        raise ArbiterInputError(f"presentation: dominant antigen {d} out of range, expected 0..7")

    def score(self, before: Readings, after: Readings, presentation: Presentation,
              outcome: IterationOutcome) -> float:
        if outcome.collided and self.collision_fails:
            return self.failure * self.collision_factor
        if self.succeeded(before, after, presentation, outcome):
            return self.success
        return self.failure * (self.collision_factor if outcome.collided else 1.0)
