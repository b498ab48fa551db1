"""The named success rules of the Table 1 reinforcer, one per antigen (the tau of Eq. 14).

The paper defers its RL scheme to its ref. [3], so every rule here is a reading of
it; docs/assumptions.md ("RL scores") says what each rewards and why. A rule judges
one iteration, given the readings before and after, the iteration's outcome and the
dominant antigen, with its options (thresholds in m or px). :func:`resolve_rules`
turns a ``rules:`` mapping (antigen -> rule name, or ``{rule: NAME, option: value}``)
into one (rule, options) pair per antigen, every name checked.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import ArbiterInputError, did_you_mean
from ..interfaces import IterationOutcome, Readings
from ..validation import check_number, is_integer
from .antigens import ANTIGENS, OBJECT_CENTRE

#: Short names of antigens 0-7 (Table 1), accepted as ``rules`` keys beside the index
#: and Table 1's own name.
ANTIGEN_KEYS = ("object_left", "object_centre", "object_right", "open", "close", "stalled",
                "blocked_behind", "marker")
#: The antigen groups a rule may judge.
GROUPS = {"object": (0, 1, 2), "open": (3,), "close": (4,), "stall": (5, 6), "marker": (7,)}
#: The options a rule may take; the reinforcer's parameters of the same names are their defaults.
OPTIONS = ("min_growth", "margin", "object_distance", "forward_distance", "stall_distance")


class Step:
    """One iteration as the rules see it: the readings before and after and the outcome."""

    __slots__ = ("reinforcer", "before", "after", "outcome")

    def __init__(self, reinforcer: Any, before: Readings, after: Readings, outcome: IterationOutcome):
        self.reinforcer, self.before, self.after, self.outcome = reinforcer, before, after, outcome

    def laser(self, when: str) -> Any:
        return self.reinforcer.reading(getattr(self, when), self.reinforcer.laser)

    def distance(self) -> float:
        return self.reinforcer.travelled(self.before, self.after, self.outcome)

    @property
    def reversing(self) -> bool:
        return self.outcome.chosen in self.reinforcer.reverse_antibodies


Judge = Callable[[Step, Mapping[str, float], int], bool]


@dataclass(frozen=True)
class Rule:
    """A named success rule: the antigen group it judges, its options and its test."""

    name: str
    group: str
    options: tuple[str, ...]
    judge: Judge
    summary: str


def _z_grew(s: Step, o: Mapping[str, float]) -> bool:
    return s.laser("after").z_min > s.laser("before").z_min + o["min_growth"]


def _forward(s: Step, o: Mapping[str, float]) -> bool:
    return not s.reversing and s.distance() >= o["forward_distance"]


def _marker(s: Step, o: Mapping[str, float], approach: bool) -> bool:
    """A door crossed, or the marker tracked before is still in view and its area grew or
    its bearing moved toward the centre (with ``approach``: grew and did not move away)."""
    if s.outcome.doors_crossed > 0:
        return True
    rf = s.reinforcer
    was = rf.reading(s.before, rf.camera).primary
    if was is None:
        return False
    now = rf.reading(s.after, rf.camera).find(was.marker)
    if now is None:
        return False
    grew = now.area > was.area + o["min_growth"]
    if approach:
        return grew and abs(now.bearing) <= abs(was.bearing)
    return grew or abs(now.bearing) < abs(was.bearing)


RULES: dict[str, Rule] = {r.name: r for r in (
    Rule("grew", "object", ("min_growth",), lambda s, o, d: _z_grew(s, o),
         "Z_min grew"),
    Rule("grew_not_reversing", "object", ("min_growth",),
         lambda s, o, d: _z_grew(s, o) and not s.reversing,
         "Z_min grew, with an antibody that does not drive backwards"),
    Rule("grew_by_margin", "object", ("margin",),
         lambda s, o, d: s.laser("after").z_min > s.laser("before").z_min + o["margin"],
         "Z_min grew by more than margin"),
    Rule("cleared", "object", ("object_distance",),
         lambda s, o, d: s.laser("after").z_min >= o["object_distance"],
         "Z_min >= object_distance afterwards"),
    Rule("grew_reverse_centre_only", "object", ("min_growth",),
         lambda s, o, d: _z_grew(s, o) and (d == OBJECT_CENTRE or not s.reversing),
         "Z_min grew; reversing counts only for an object in the centre (reading B)"),
    Rule("distance", "open", ("forward_distance",), lambda s, o, d: _forward(s, o),
         "moved forward at least forward_distance"),
    Rule("distance_no_object", "open", ("forward_distance", "object_distance"),
         lambda s, o, d: _forward(s, o) and s.laser("after").z_min >= o["object_distance"],
         "moved forward at least forward_distance and no object afterwards"),
    Rule("distance_zav", "open", ("forward_distance",),
         lambda s, o, d: _forward(s, o) and s.laser("after").z_av >= s.laser("before").z_av,
         "moved forward at least forward_distance and Z_av did not shrink"),
    Rule("zav_grew", "close", ("min_growth",),
         lambda s, o, d: s.laser("after").z_av > s.laser("before").z_av + o["min_growth"],
         "Z_av grew"),
    Rule("moved", "stall", ("stall_distance",), lambda s, o, d: s.distance() >= o["stall_distance"],
         "travelled at least stall_distance"),
    Rule("moved_clear", "stall", ("stall_distance", "object_distance"),
         lambda s, o, d: s.distance() >= o["stall_distance"] and s.laser("after").z_min >= o["object_distance"],
         "travelled at least stall_distance and no object afterwards (Z_min >= object_distance)"),
    Rule("marker_progress", "marker", ("min_growth",), lambda s, o, d: _marker(s, o, False),
         "a door crossed, or the same marker grew or moved toward the centre"),
    Rule("marker_approach", "marker", ("min_growth",), lambda s, o, d: _marker(s, o, True),
         "a door crossed, or the same marker grew and did not move away from the centre"),
)}

#: The rule names of each group (antigen 4 has one rule).
GROUP_RULES = {g: tuple(n for n, r in RULES.items() if r.group == g) for g in GROUPS}
OBJECT_RULES = GROUP_RULES["object"]
OPEN_RULES = GROUP_RULES["open"]
STALL_RULES = GROUP_RULES["stall"]
MARKER_RULES = GROUP_RULES["marker"]


#: The reinforcer parameter that sets each group's default rule (the name an error points at).
SHORTHANDS = {"object": "object_rule", "open": "open_rule", "stall": "stall_rule", "marker": "marker_rule"}


def group_of(antigen: int) -> str:
    return next(g for g, members in GROUPS.items() if antigen in members)


def antigen_index(key: Any) -> int:
    """The antigen 0-7 a ``rules`` key names: its index, short name or Table 1 name."""
    if is_integer(key) and 0 <= key < len(ANTIGENS):
        return key
    if isinstance(key, str):
        if key.isdigit() and int(key) < len(ANTIGENS):
            return int(key)
        for names in (ANTIGEN_KEYS, ANTIGENS):
            if key in names:
                return names.index(key)
    words = [k for k in ANTIGEN_KEYS] + [a for a in ANTIGENS]
    raise ArbiterInputError(f"rules: unknown antigen {key!r}{did_you_mean(str(key), words)}; expected "
                            f"0-{len(ANTIGENS) - 1} or one of {', '.join(ANTIGEN_KEYS)}")


def _entry(antigen: int, label: str, value: Any, default: str) -> tuple[str, dict[str, Any]]:
    """(rule name, given options) of one ``rules`` entry: a name or a mapping."""
    if isinstance(value, str):
        return value, {}
    if isinstance(value, Mapping):
        given = dict(value)
        name = given.pop("rule", default)
        if not isinstance(name, str):
            raise ArbiterInputError(f"rules.{label}.rule: expected a rule name, got {name!r}")
        return name, given
    raise ArbiterInputError(f"rules.{label}: expected a rule name or a mapping "
                            f"{{rule: NAME, option: value}}, got {value!r}")


def check_rule(label: str, antigen: int, name: str, given: Mapping[str, Any],
               defaults: Mapping[str, float]) -> tuple[Rule, dict[str, float]]:
    """The rule ``name`` for ``antigen`` with its options: ``given`` over ``defaults``."""
    allowed = GROUP_RULES[group_of(antigen)]
    if name not in allowed:
        raise ArbiterInputError(f"{label}: unknown rule {name!r} for antigen {antigen} ({ANTIGENS[antigen]})"
                                f"{did_you_mean(name, allowed)}; expected one of {', '.join(allowed)}")
    rule = RULES[name]
    for key in given:
        if key not in rule.options:
            raise ArbiterInputError(f"{label}: unknown option {key!r} of rule {name!r}"
                                    f"{did_you_mean(str(key), rule.options)}; its options: {', '.join(rule.options)}")
    opts = {k: check_number(f"{label}.{k}", given.get(k, defaults[k]), low=0.0) for k in rule.options}
    return rule, opts


def resolve_rules(rules: Any, base: Mapping[str, str],
                  defaults: Mapping[str, float]) -> tuple[tuple[Rule, dict[str, float]], ...]:
    """One (rule, options) per antigen 0-7: ``rules`` entries over the group defaults ``base``
    (group -> rule name, from ``object_rule`` / ``open_rule``)."""
    if rules is None:
        rules = {}
    if not isinstance(rules, Mapping):
        raise ArbiterInputError(f"rules: expected a mapping of antigen -> rule, got {rules!r}")
    chosen: dict[int, tuple[str, str, dict[str, Any]]] = {}
    for key, value in rules.items():
        antigen = antigen_index(key)
        if antigen in chosen:
            raise ArbiterInputError(f"rules: antigen {antigen} ({ANTIGENS[antigen]}) is given twice, "
                                    f"as {chosen[antigen][0]!r} and {key!r}")
        name, given = _entry(antigen, str(key), value, base[group_of(antigen)])
        chosen[antigen] = (str(key), name, given)
    out = []
    for antigen in range(len(ANTIGENS)):
        key, name, given = chosen.get(antigen, (ANTIGEN_KEYS[antigen], base[group_of(antigen)], {}))
        label = f"rules.{key}" if antigen in chosen else SHORTHANDS.get(group_of(antigen), f"rules.{key}")
        out.append(check_rule(label, antigen, name, given, defaults))
    return tuple(out)
