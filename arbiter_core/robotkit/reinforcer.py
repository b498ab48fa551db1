"""The RL scores tau of Eq. 14 by the dominant antigen of Table 1 (our specification: the paper
defers to [3]); a robot plugin registers a subclass with its ``name`` and default distances
(class attribute ``DEFAULTS``)."""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from ..errors import ArbiterInputError, did_you_mean
from ..interfaces import IterationOutcome, Readings, Reinforcer
from ..network import Presentation
from ..validation import check_choice, check_flag, check_indices, check_number, require_reading
from .antibodies import REVERSE_ANTIBODIES
from .antigens import ANTIGENS
from .rules import MARKER_RULES, OBJECT_RULES, OPEN_RULES, OPTIONS, STALL_RULES, Step, resolve_rules


def _shorthand(name: str, value: Any, choices: tuple[str, ...]) -> str:
    """``value`` if it names one of ``choices``, else a one-line error with a did-you-mean."""
    try:
        return check_choice(name, value, choices)
    except ArbiterInputError as exc:
        raise ArbiterInputError(f"{exc}{did_you_mean(value, choices) if isinstance(value, str) else ''}") from None


class Table1Reinforcer(Reinforcer):
    """Success or failure of an iteration's action, judged by its dominant antigen.

    Success is judged by the rule of the dominant antigen (:mod:`.rules`). ``rules``
    maps an antigen (index 0-7, short name ``object_left`` .. ``marker`` or Table 1's
    name) to a rule name or ``{rule: NAME, option: value}``; an entry without ``rule``
    keeps the antigen's default rule with other options. ``object_rule``,
    ``open_rule``, ``stall_rule`` and ``marker_rule`` set the default rule of antigens
    0-2, 3, 5-6 and 7 (shorthands). Defaults: 0-2 (object left/centre/right) by
    ``object_rule``; 3 (open space) by ``open_rule``; 4 (Z_av low) ``zav_grew``: Z_av
    grew; 5, 6 (stalled, blocked behind) by ``stall_rule``, default ``moved``: the robot
    is no longer stalled, it travelled at least ``stall_distance`` (0.01 m); or
    ``moved_clear``: that, and no object afterwards (Z_min >= ``object_distance``): the
    robot got clear of what it ran into; 7 (marker) by ``marker_rule``, default
    ``marker_progress``: a door was crossed, or the same marker is still in view and its
    apparent size grew or its bearing moved toward the centre; or ``marker_approach``: a
    door was crossed, or the same marker grew and its bearing did not move away from the
    centre (both at once: heading for the marker, not merely nearer it or facing it).
    The parameters ``min_growth``, ``margin``, ``object_distance``, ``forward_distance``
    and ``stall_distance`` are the defaults of the rules' options of the same names.

    The defaults are the reading chosen by the readings study (examples/rl-readings.yaml, docs/assumptions.md):
    ``object_rule: grew_reverse_centre_only`` (reading B) and ``forward_distance: 0.75``
    (reading A); the project's first reading was ``grew`` and 0.25 m
    (``examples/paper-first-rules.yaml``).

    ``object_rule`` (the paper defers its RL scheme to its ref. [3], so each is a reading):

    - ``grew``: Z_min grew. Moving away from the object is what avoiding it means.
    - ``grew_not_reversing``: Z_min grew and the antibody does not drive backwards
      (``reverse_antibodies``). Backing off grows Z_min almost always, so ``grew``
      rewards reversing for every object and the robot learns to retreat rather than
      steer past.
    - ``grew_by_margin``: Z_min grew by more than ``margin`` (0.05 m, five times the
      laser's noise sigma). Under ``grew`` a robot standing still succeeds half the
      time on noise alone; a margin asks for a real move away.
    - ``grew_reverse_centre_only`` (reading B, default): Z_min grew, and a reversing antibody
      counts only for an object in the centre: for objects left and right it is
      ``grew_not_reversing``, for the centre ``grew`` (Table 3 half-disallows the
      reverse antibodies for objects left and right, not for the centre).
    - ``cleared``: Z_min >= ``object_distance`` (0.55 m, Table 1's object threshold)
      afterwards: the object no longer presents. Only an action that ends the
      situation counts, however far it started from.

    ``open_rule``: all rules first ask that the robot moved forward at least
    ``forward_distance`` (0.75 m) with an antibody that does not drive backwards.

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

    The distances above (``forward_distance``, ``stall_distance``, ``margin``,
    ``object_distance``) and the sensor names (``laser``, ``odometry``, ``camera``) are
    the paper robot's; a robot's subclass sets its own in ``DEFAULTS``.
    """

    DEFAULTS: dict = {"forward_distance": 0.75, "stall_distance": 0.01, "margin": 0.05, "object_distance": 0.55,
                      "laser": "laser", "odometry": "odometry", "camera": "camera"}

    def __init__(self, success: float = 0.1, failure: float = -0.1, collision_factor: float = 2.0,
                 collision_fails: bool = True, forward_distance: float | None = None,
                 stall_distance: float | None = None, min_growth: float = 0.0,
                 reverse_antibodies: Iterable[int] = REVERSE_ANTIBODIES,
                 object_rule: str = "grew_reverse_centre_only", open_rule: str = "distance",
                 margin: float | None = None, object_distance: float | None = None, stall_rule: str = "moved",
                 marker_rule: str = "marker_progress", rules: Any = None,
                 laser: str | None = None, odometry: str | None = None, camera: str | None = None):
        given = {"forward_distance": forward_distance, "stall_distance": stall_distance, "margin": margin,
                 "object_distance": object_distance, "laser": laser, "odometry": odometry, "camera": camera}
        d = {k: self.DEFAULTS[k] if v is None else v for k, v in given.items()}
        forward_distance, stall_distance, margin = d["forward_distance"], d["stall_distance"], d["margin"]
        object_distance, laser, odometry, camera = d["object_distance"], d["laser"], d["odometry"], d["camera"]
        self.success = check_number("success", success)
        self.failure = check_number("failure", failure)
        self.collision_factor = check_number("collision_factor", collision_factor, low=0.0)
        self.collision_fails = check_flag("collision_fails", collision_fails)
        self.forward_distance = check_number("forward_distance", forward_distance, low=0.0)
        self.stall_distance = check_number("stall_distance", stall_distance, low=0.0)
        self.min_growth = check_number("min_growth", min_growth, low=0.0)
        self.margin = check_number("margin", margin, low=0.0)
        self.object_distance = check_number("object_distance", object_distance, low=0.0)
        self.object_rule = _shorthand("object_rule", object_rule, OBJECT_RULES)
        self.open_rule = _shorthand("open_rule", open_rule, OPEN_RULES)
        self.stall_rule = _shorthand("stall_rule", stall_rule, STALL_RULES)
        self.marker_rule = _shorthand("marker_rule", marker_rule, MARKER_RULES)
        self.reverse_antibodies = check_indices("reverse_antibodies", reverse_antibodies)
        self.laser, self.odometry, self.camera = laser, odometry, camera
        defaults = {k: getattr(self, k) for k in OPTIONS}
        self.rules = resolve_rules(rules, {"object": self.object_rule, "open": self.open_rule, "close": "zav_grew",
                                           "stall": self.stall_rule, "marker": self.marker_rule}, defaults)

    def rule_of(self, antigen: int) -> tuple[str, dict[str, float]]:
        """The name and options of the rule that judges ``antigen``."""
        rule, opts = self.rules[antigen]
        return rule.name, dict(opts)

    def reading(self, readings: Readings, name: str) -> Any:
        """The reading of sensor ``name`` (an input error naming this reinforcer if absent)."""
        return require_reading(readings, name, f"reinforcer {self.name!r}")

    def travelled(self, before: Readings, after: Readings, outcome: IterationOutcome) -> float:
        """Path length over the iteration: the odometer if read, else the outcome's distance."""
        b, a = before.get(self.odometry), after.get(self.odometry)
        if a is not None and b is not None:
            return a.total - b.total
        return outcome.distance

    def succeeded(self, before: Readings, after: Readings, presentation: Presentation,
                  outcome: IterationOutcome) -> bool:
        """Whether the action succeeded by the rule of the dominant antigen (collisions aside)."""
        d = presentation.dominant
        if not 0 <= d < len(self.rules):
            raise ArbiterInputError(f"presentation: dominant antigen {d} out of range, expected 0..{len(ANTIGENS) - 1}")
        rule, opts = self.rules[d]
        return rule.judge(Step(self, before, after, outcome), opts, d)

    def score(self, before: Readings, after: Readings, presentation: Presentation,
              outcome: IterationOutcome) -> float:
        if outcome.collided and self.collision_fails:
            return self.failure * self.collision_factor
        if self.succeeded(before, after, presentation, outcome):
            return self.success
        return self.failure * (self.collision_factor if outcome.collided else 1.0)

