"""The RL scores tau of Eq. 14 for the Pioneer (our specification: the paper defers to [3])."""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from arbiter_core import ArbiterInputError, IterationOutcome, Presentation, Readings, Reinforcer
from arbiter_core.validation import check_choice, check_flag, check_indices, check_number, require_reading

from .antibodies import REVERSE_ANTIBODIES
from .detector import (BLOCKED_BEHIND, CLOSE, MARKER, OBJECT_CENTRE, OBJECT_LEFT, OBJECT_RIGHT, OPEN,
                       STALLED)


#: The success rules of antigens 0-2 (objects), the first being today's default.
OBJECT_RULES = ("grew", "grew_not_reversing", "grew_by_margin", "cleared")
#: The success rules of antigen 3 (open space), the first being today's default.
OPEN_RULES = ("distance", "distance_no_object", "distance_zav")


class PioneerReinforcer(Reinforcer):
    """Success or failure of an iteration's action, judged by its dominant antigen.

    Success: 0-2 (object left/centre/right) by ``object_rule``; 3 (open space) by
    ``open_rule``; 4 (Z_av low) Z_av grew; 5, 6 (stalled, blocked behind) the robot is
    no longer stalled: it travelled at least ``stall_distance`` (0.01 m); 7 (marker) a
    door was crossed, or the same marker is still in view and its apparent size grew
    or its bearing moved toward the centre.

    ``object_rule`` (the paper defers its RL scheme to its ref. [3], so each is a reading):

    - ``grew`` (default): Z_min grew. Moving away from the object is what avoiding it means.
    - ``grew_not_reversing``: Z_min grew and the antibody does not drive backwards
      (``reverse_antibodies``). Backing off grows Z_min almost always, so ``grew``
      rewards reversing for every object and the robot learns to retreat rather than
      steer past.
    - ``grew_by_margin``: Z_min grew by more than ``margin`` (0.05 m, five times the
      laser's noise sigma). Under ``grew`` a robot standing still succeeds half the
      time on noise alone; a margin asks for a real move away.
    - ``cleared``: Z_min >= ``object_distance`` (0.55 m, Table 1's object threshold)
      afterwards: the object no longer presents. Only an action that ends the
      situation counts, however far it started from.

    ``open_rule``: all rules first ask that the robot moved forward at least
    ``forward_distance`` (0.25 m) with an antibody that does not drive backwards.

    - ``distance`` (default): that alone. Open space is for making progress.
    - ``distance_no_object``: also no object afterwards (Z_min >= ``object_distance``):
      a fast move that ends in front of a wall is not good use of open space.
    - ``distance_zav``: also Z_av did not shrink: the robot kept to the open space
      instead of heading into a narrowing.

    "Grew" means by more than ``min_growth`` (m or px, default 0: strictly larger),
    for Z_min (except under ``grew_by_margin``), Z_av and the marker's area.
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
                 object_rule: str = "grew", open_rule: str = "distance", margin: float = 0.05,
                 object_distance: float = 0.55,
                 laser: str = "laser", odometry: str = "odometry", camera: str = "camera"):
        self.success = check_number("success", success)
        self.failure = check_number("failure", failure)
        self.collision_factor = check_number("collision_factor", collision_factor, low=0.0)
        self.collision_fails = check_flag("collision_fails", collision_fails)
        self.forward_distance = check_number("forward_distance", forward_distance, low=0.0)
        self.stall_distance = check_number("stall_distance", stall_distance, low=0.0)
        self.min_growth = check_number("min_growth", min_growth, low=0.0)
        self.margin = check_number("margin", margin, low=0.0)
        self.object_distance = check_number("object_distance", object_distance, low=0.0)
        self.object_rule = check_choice("object_rule", object_rule, OBJECT_RULES)
        self.open_rule = check_choice("open_rule", open_rule, OPEN_RULES)
        self.reverse_antibodies = check_indices("reverse_antibodies", reverse_antibodies)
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
            return self._object_succeeded(before, after, outcome)
        if d == OPEN:
            return self._open_succeeded(before, after, outcome)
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

    def _object_succeeded(self, before: Readings, after: Readings, outcome: IterationOutcome) -> bool:
        """Antigens 0-2 by ``object_rule`` (see the class docstring)."""
        rule = self.object_rule
        z_after = self._get(after, self.laser).z_min
        if rule == "cleared":
            return z_after >= self.object_distance
        z_before = self._get(before, self.laser).z_min
        if rule == "grew_by_margin":
            return z_after > z_before + self.margin
        grew = z_after > z_before + self.min_growth
        if rule == "grew_not_reversing":
            return grew and outcome.chosen not in self.reverse_antibodies
        return grew

    def _open_succeeded(self, before: Readings, after: Readings, outcome: IterationOutcome) -> bool:
        """Antigen 3 by ``open_rule`` (see the class docstring)."""
        if (outcome.chosen in self.reverse_antibodies
                or self._distance(before, after, outcome) < self.forward_distance):
            return False
        rule = self.open_rule
        if rule == "distance_no_object":
            return self._get(after, self.laser).z_min >= self.object_distance
        if rule == "distance_zav":
            return self._get(after, self.laser).z_av >= self._get(before, self.laser).z_av
        return True

    def score(self, before: Readings, after: Readings, presentation: Presentation,
              outcome: IterationOutcome) -> float:
        if outcome.collided and self.collision_fails:
            return self.failure * self.collision_factor
        if self.succeeded(before, after, presentation, outcome):
            return self.success
        return self.failure * (self.collision_factor if outcome.collided else 1.0)

