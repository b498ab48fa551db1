"""The probabilistic arbiters R1-R9 of Table 4, and RL-only, as one configurable scheme.

Every system computes alpha, the antibody of best match S1 (Eq. 6), and then either
runs it or an alternative mu. Which probabilities apply depends on a *condition*,
which splits the iterations into *cases*; each case says how the antibody is drawn.

Parameter schema (plain data, so YAML experiment configs pass it through)::

    condition: always | rl_outcome | stall        (default "always")
    cases:                                        one entry per case of the condition
      <case>: {weights: [alpha, 2nd, 3rd, ...]}   probabilities of the ranks by S1
      <case>: {mu: 0.2, alternative: uniform}     reject alpha with probability mu and
      <case>: {mu: 0.2, alternative: roulette}    draw another antibody (R1 / R2)
      <case>: {mu: 0.5, ranks: [2, 1, 1]}         reject alpha with probability mu and draw
                                                  the 2nd, 3rd, ... best in these proportions
    stall_antigens: [5, 6]                        condition "stall" only
    first_case: success                           condition "rl_outcome" only

Cases per condition: ``always`` -> ``always``; ``rl_outcome`` -> ``success``
(``network.last_tau > 0``) and ``failure`` (otherwise), with ``first_case`` used on
the first iteration (``last_tau is None``); ``stall`` -> ``stalled`` (the current or
the previous dominant antigen is in ``stall_antigens``) and ``free``.

Ranks come from :func:`arbiter_core.immune.ranked` on S1: descending, lowest index on
ties; rank 0 is alpha. ``R1`` ... ``R9`` and ``rl-only`` are registered presets:
``create_arbiter("R8")`` behaves exactly like
``create_arbiter("probabilistic", **PRESETS["R8"])``.
"""
from __future__ import annotations

import copy
import math
from bisect import bisect_right
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from arbiter_core import Arbiter, ArbiterInputError, ImmuneNetwork, Presentation, Selection
from arbiter_core.immune import Match, ranked
from arbiter_core.validation import check_antigen_indices, check_number

#: Cases of each condition, in the order the arbiter indexes them.
CONDITIONS: dict[str, tuple[str, ...]] = {
    "always": ("always",),
    "rl_outcome": ("success", "failure"),
    "stall": ("stalled", "free"),
}
ALTERNATIVES = ("uniform", "roulette")
DEFAULT_STALL_ANTIGENS = (5, 6)
DEFAULT_FIRST_CASE = "success"
#: Tolerance on the sum of a case's weights.
WEIGHT_TOLERANCE = 1e-9

_ALWAYS, _RL, _STALL = 0, 1, 2
_RANKED, _UNIFORM, _ROULETTE = 0, 1, 2


def _ordinal(k: int) -> str:
    n = k + 1
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def _is_list(value: Any) -> bool:
    return isinstance(value, Sequence) and not isinstance(value, (str, bytes)) or isinstance(value, np.ndarray)


def _compile_case(path: str, spec: Any) -> tuple[tuple, dict, int]:
    """(hot-path tuple without record, canonical config, minimum N) of one case."""
    if not isinstance(spec, Mapping):
        raise ArbiterInputError(
            f"{path}: expected a mapping, either {{weights: [alpha, 2nd, ...]}} or "
            f"{{mu: <probability>, alternative: uniform|roulette}}, got {spec!r}")
    keys = set(spec)
    for key in keys:
        if key not in ("weights", "mu", "alternative", "ranks"):
            raise ArbiterInputError(
                f"{path}: unknown key {key!r}; expected 'weights', or 'mu' with 'alternative' or 'ranks'")
    if "ranks" in keys:
        return _compile_ranks(path, spec)
    if "weights" in keys:
        if keys != {"weights"}:
            extra = ", ".join(repr(k) for k in sorted(keys - {"weights"}))
            raise ArbiterInputError(
                f"{path}: 'weights' cannot be combined with {extra}; expected either "
                f"'weights' alone or 'mu' and 'alternative'")
        return _compile_weights(f"{path}.weights", spec["weights"])
    missing = [k for k in ("mu", "alternative") if k not in keys]
    if missing:
        raise ArbiterInputError(
            f"{path}: missing {' and '.join(repr(m) for m in missing)}; expected either "
            f"{{weights: [...]}} or {{mu: <probability>, alternative: uniform|roulette}}")
    mu = check_number(f"{path}.mu", spec["mu"], low=0.0, high=1.0)
    alt = spec["alternative"]
    if alt not in ALTERNATIVES:
        raise ArbiterInputError(
            f"{path}.alternative: expected one of {', '.join(ALTERNATIVES)}, got {alt!r}")
    mode = _UNIFORM if alt == "uniform" else _ROULETTE
    return (mode, (), mu), {"mu": mu, "alternative": alt}, (2 if mu > 0 else 1)


def _compile_weights(wpath: str, raw: Any) -> tuple[tuple, dict, int]:
    """A ``{weights: [alpha, 2nd, ...]}`` case: probabilities of the ranks by S1."""
    if not _is_list(raw) or len(raw) == 0:
        raise ArbiterInputError(
            f"{wpath}: expected a non-empty list of probabilities [alpha, 2nd, 3rd, ...], got {raw!r}")
    weights = [check_number(f"{wpath}[{k}]", w) for k, w in enumerate(raw)]
    for k, w in enumerate(weights):
        if w < 0:
            raise ArbiterInputError(
                f"{wpath}[{k}]: expected a probability >= 0 for the {_ordinal(k)} best, got {raw[k]!r}")
    total = math.fsum(weights)
    if abs(total - 1.0) > WEIGHT_TOLERANCE:
        raise ArbiterInputError(
            f"{wpath}: expected probabilities summing to 1 (within {WEIGHT_TOLERANCE:g}), "
            f"got {total!r}")
    while weights[-1] == 0.0:   # a trailing rank that is never drawn needs no antibody
        weights.pop()
    cum, acc = [], 0.0
    for w in weights:
        acc += w
        cum.append(acc)
    cum[-1] = 1.0                 # u < 1 always lands in a rank with positive weight
    return (_RANKED, tuple(cum), 0.0), {"weights": [float(w) for w in raw]}, len(weights)


def _compile_ranks(path: str, spec: Mapping[str, Any]) -> tuple[tuple, dict, int]:
    """A ``{mu: p, ranks: [r2, r3, ...]}`` case: alpha with probability 1 - mu, else the
    2nd, 3rd, ... best in proportion to ``ranks`` (Table 4's R5-R9 use [2, 1, 1])."""
    keys = set(spec)
    if keys != {"mu", "ranks"}:
        extra = ", ".join(repr(k) for k in sorted(keys - {"mu", "ranks"})) or "nothing"
        raise ArbiterInputError(
            f"{path}: 'ranks' goes with 'mu' alone (got {extra} besides); expected "
            f"{{mu: <probability>, ranks: [2nd, 3rd, ...]}}")
    mu = check_number(f"{path}.mu", spec["mu"], low=0.0, high=1.0)
    rpath, raw = f"{path}.ranks", spec["ranks"]
    if not _is_list(raw) or len(raw) == 0:
        raise ArbiterInputError(
            f"{rpath}: expected a non-empty list of relative weights [2nd, 3rd, ...], got {raw!r}")
    rel = [check_number(f"{rpath}[{k}]", r, low=0.0) for k, r in enumerate(raw)]
    share = math.fsum(rel)
    if share <= 0:
        raise ArbiterInputError(f"{rpath}: expected at least one weight > 0, got {raw!r}")
    hot, _, need = _compile_weights(rpath, [1.0 - mu] + [mu * r / share for r in rel])
    return hot, {"mu": mu, "ranks": rel}, need


class ProbabilisticArbiter(Arbiter):
    """Configurable probabilistic arbitration: alpha by S1 (Eq. 6), or an alternative by condition.

    ``condition`` is ``"always"``, ``"rl_outcome"`` or ``"stall"``; ``cases`` maps each
    case of the condition to ``{"weights": [alpha, 2nd, ...]}`` or
    ``{"mu": p, "alternative": "uniform" | "roulette"}`` or ``{"mu": p, "ranks": [2nd, ...]}``;
    ``stall_antigens``
    (stall only, default [5, 6]); ``first_case`` (rl_outcome only, default
    ``"success"``): the case of the first iteration. Default: R1.
    """

    name = "probabilistic"
    uses_concentrations = False

    def __init__(self, condition: str = "always", cases: Mapping[str, Any] | None = None,
                 stall_antigens: Sequence[int] | None = None, first_case: str | None = None):
        if cases is None and condition == "always":
            cases = {"always": {"mu": 0.2, "alternative": "uniform"}}
        self._configure(condition, cases, stall_antigens, first_case)
        self._prev: int | None = None

    # -- configuration ----------------------------------------------------------
    def _configure(self, condition: Any, cases: Any, stall_antigens: Any, first_case: Any) -> None:
        if not isinstance(condition, str) or condition not in CONDITIONS:
            raise ArbiterInputError(
                f"condition: expected one of {', '.join(CONDITIONS)}, got {condition!r}")
        names = CONDITIONS[condition]
        want = " and ".join(repr(n) for n in names)
        if not isinstance(cases, Mapping):
            raise ArbiterInputError(
                f"cases: expected a mapping with the case{'s' if len(names) > 1 else ''} {want} "
                f"of condition {condition!r}, got {cases!r}")
        for key in cases:
            if key not in names:
                raise ArbiterInputError(
                    f"cases: unknown case {key!r} for condition {condition!r}; expected {want}")
        for key in names:
            if key not in cases:
                raise ArbiterInputError(
                    f"cases: missing case {key!r}; condition {condition!r} expects {want}")
        compiled, canon, min_n, min_n_path = [], {}, 1, "cases"
        for key in names:
            path = f"cases.{key}"
            hot, conf, need = _compile_case(path, cases[key])
            record = MappingProxyType({"condition": key})
            compiled.append(hot + (record,))
            canon[key] = conf
            if need > min_n:
                min_n, min_n_path = need, path + next(f".{k}" for k in ("weights", "ranks", "mu") if k in conf)
        config: dict[str, Any] = {"condition": condition, "cases": canon}

        stall: frozenset[int] = frozenset()
        if condition == "stall":
            raw = DEFAULT_STALL_ANTIGENS if stall_antigens is None else stall_antigens
            if not _is_list(raw):
                raise ArbiterInputError(f"stall_antigens: expected a non-empty list of antigen indices, got {raw!r}")
            stall = check_antigen_indices("stall_antigens", raw, allow_empty=False)
            config["stall_antigens"] = [int(j) for j in raw]
        elif stall_antigens is not None:
            raise ArbiterInputError(
                f"stall_antigens: only used with condition 'stall', not {condition!r}; remove it")

        first = None
        if condition == "rl_outcome":
            fc = DEFAULT_FIRST_CASE if first_case is None else first_case
            if fc not in names:
                raise ArbiterInputError(
                    f"first_case: expected {want} (the case used when network.last_tau is None), "
                    f"got {fc!r}")
            first = compiled[names.index(fc)]
            config["first_case"] = fc
        elif first_case is not None:
            raise ArbiterInputError(
                f"first_case: only used with condition 'rl_outcome', not {condition!r}; remove it")

        self._condition = {"always": _ALWAYS, "rl_outcome": _RL, "stall": _STALL}[condition]
        self._cases = tuple(compiled)
        self._first = first
        self._stall = stall
        self._min_n = min_n
        self._min_n_path = min_n_path
        self._config = config

    @property
    def config(self) -> dict[str, Any]:
        """The canonical configuration: ``create_arbiter("probabilistic", **arb.config)``
        builds an arbiter that behaves identically."""
        return copy.deepcopy(self._config)

    @property
    def min_antibodies(self) -> int:
        """The smallest N this configuration works with: one more than the highest rank
        of positive weight, or 2 when a case rejects alpha with mu > 0."""
        return self._min_n

    def __getstate__(self) -> dict[str, Any]:
        return {"config": self._config, "prev": self._prev}

    def __setstate__(self, state: dict[str, Any]) -> None:
        c = state["config"]
        self._configure(c["condition"], c["cases"], c.get("stall_antigens"), c.get("first_case"))
        self._prev = state["prev"]

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, config={self._config!r})"

    # -- lifecycle --------------------------------------------------------------
    def reset(self, network: ImmuneNetwork, rng: np.random.Generator | None = None) -> None:
        """Forget the previous dominant antigen; check the network has enough antibodies."""
        self._prev = None
        if network.paratope.shape[0] < self._min_n:
            self._too_few(network.paratope.shape[0])

    def _too_few(self, N: int) -> None:
        path, need = self._min_n_path, self._min_n
        if path.endswith(".mu"):
            raise ArbiterInputError(
                f"{path}: an alternative to alpha needs at least 2 antibodies, the network has N={N}")
        raise ArbiterInputError(
            f"{path}: the {_ordinal(need - 1)} best (rank {need - 1}) has a positive weight but the "
            f"network has N={N} antibodies (ranks 0..{N - 1}); expected at most {N} weights")

    def _current(self, network: ImmuneNetwork, dominant: int) -> tuple:
        """The compiled case of an iteration whose dominant antigen is ``dominant``, by the
        condition: the one case function (it changes no state)."""
        if self._condition == _ALWAYS:
            return self._cases[0]
        if self._condition == _STALL:
            stall = self._stall
            return self._cases[0 if (dominant in stall or self._prev in stall) else 1]
        tau = network.last_tau
        return self._first if tau is None else self._cases[0 if tau > 0 else 1]

    def case(self, network: ImmuneNetwork, presentation: Presentation) -> str:
        """The case the next :meth:`choose` would use (does not change any state)."""
        return self._current(network, presentation.dominant)[3]["condition"]

    def fused(self, network: ImmuneNetwork) -> Any:
        """This arbiter's part of a compiled episode (:mod:`arbiter_core.fused`); None for a
        subclass other than the registered presets, whose selection may differ."""
        if type(self) not in ARBITERS:
            return None
        from .fused import arbiter_part
        return arbiter_part(self, *network.paratope.shape)

    # -- the hot path -----------------------------------------------------------
    def choose(self, network: ImmuneNetwork, match: Match,
               rng: np.random.Generator | None = None) -> Selection:
        """Alpha (Eq. 6); then alpha or an alternative, with the current case's probabilities.

        ``rng`` is required: every choice is drawn from it (a missing one is an error,
        not a fresh unseeded generator, so that the same seed always gives the same run).
        """
        P = network.paratope
        N = P.shape[0]
        if N < self._min_n:
            self._too_few(N)
        d = match.dominant
        try:
            u = rng.random()
        except AttributeError:
            raise ArbiterInputError(_no_generator(self.name, rng)) from None
        mode, cum, mu, record = self._current(network, d)
        if self._condition == _STALL:
            self._prev = d
        a = match.alpha
        if mode == _RANKED:
            k = bisect_right(cum, u)
            if k == 0:
                return Selection(a, a, record)
            return Selection(a, int(ranked(match.S1)[k]), record)
        if u >= mu:
            return Selection(a, a, record)
        if mode == _ROULETTE:                        # Eq. 15 on P[:, d], alpha excluded
            w = P[:, d].copy()
            w[a] = 0.0
            c = w.cumsum()
            total = float(c[-1])
            if total > 0.0:
                return Selection(a, int(c.searchsorted(rng.random() * total, side="right")), record)
        k = int(rng.random() * (N - 1))              # uniform over the N - 1 others
        return Selection(a, k + (k >= a), record)


def _no_generator(name: str, rng: Any) -> str:
    return (f"select: arbiter {name!r} draws its choices from rng: pass a numpy Generator, "
            f"e.g. rng=numpy.random.default_rng(seed), got {type(rng).__name__}")


# -- the presets of Table 4 ---------------------------------------------------------

def _always(case: dict) -> dict:
    return {"condition": "always", "cases": {"always": case}}


def _stall(stalled: list[float], free: list[float]) -> dict:
    return {"condition": "stall", "cases": {"stalled": {"weights": stalled}, "free": {"weights": free}},
            "stall_antigens": list(DEFAULT_STALL_ANTIGENS)}


#: The configuration form of every preset (Table 4; RL-only from reference [3]).
PRESETS: dict[str, dict[str, Any]] = {
    "rl-only": _always({"weights": [1.0]}),
    "R1": _always({"mu": 0.2, "alternative": "uniform"}),
    "R2": _always({"mu": 0.2, "alternative": "roulette"}),
    "R3": _always({"weights": [0.80, 0.20]}),
    "R4": _always({"weights": [0.80, 0.10, 0.10]}),
    "R5": _always({"weights": [0.80, 0.10, 0.05, 0.05]}),
    "R6": {"condition": "rl_outcome",
           "cases": {"success": {"weights": [0.86, 0.07, 0.035, 0.035]},
                     "failure": {"weights": [0.72, 0.14, 0.07, 0.07]}},
           "first_case": DEFAULT_FIRST_CASE},
    "R7": _stall([0.67, 0.165, 0.0825, 0.0825], [0.85, 0.075, 0.0375, 0.0375]),
    "R8": _stall([0.50, 0.25, 0.125, 0.125], [0.87, 0.065, 0.0325, 0.0325]),
    "R9": _stall([0.25, 0.375, 0.1875, 0.1875], [0.98, 0.01, 0.005, 0.005]),
}


class _Preset(ProbabilisticArbiter):
    """A fixed configuration of :class:`ProbabilisticArbiter`."""

    #: The ``probabilistic`` parameters this preset stands for.
    params: ClassVar[Mapping[str, Any]] = MappingProxyType({})

    def __init__(self) -> None:
        super().__init__(**copy.deepcopy(dict(self.params)))


class _StallPreset(_Preset):
    """A stall-conditioned preset (R7-R9); only ``stall_antigens`` may be changed."""

    def __init__(self, stall_antigens: Sequence[int] = DEFAULT_STALL_ANTIGENS) -> None:
        params = copy.deepcopy(dict(self.params))
        params["stall_antigens"] = stall_antigens
        ProbabilisticArbiter.__init__(self, **params)


class _RLPreset(_Preset):
    """An RL-outcome preset (R6); only ``first_case`` may be changed."""

    def __init__(self, first_case: str = DEFAULT_FIRST_CASE) -> None:
        params = copy.deepcopy(dict(self.params))
        params["first_case"] = first_case
        ProbabilisticArbiter.__init__(self, **params)


#: (name, base, docstring) of every preset, in registration order.
_PRESET_TABLE: tuple[tuple[str, type[_Preset], str], ...] = (
    ("rl-only", _Preset, "RL only: always the best match alpha (the greedy baseline of reference [3])."),
    ("R1", _Preset, "R1 (Table 4): 20% any antibody but alpha, with equal probability."),
    ("R2", _Preset, "R2 (Table 4): 20% any antibody but alpha, by RL score (Eq. 15 roulette on P[:, d])."),
    ("R3", _Preset, "R3 (Table 4): alpha 80%, 2nd best 20%."),
    ("R4", _Preset, "R4 (Table 4): alpha 80%, 2nd or 3rd best 10% each."),
    ("R5", _Preset, "R5 (Table 4): alpha 80%, 2nd / 3rd / 4th best 10 / 5 / 5%."),
    ("R6", _RLPreset,
     "R6 (Table 4): 72/14/7/7% after an unsuccessful RL score, 86/7/3.5/3.5% after a successful one."),
    ("R7", _StallPreset,
     "R7 (Table 4): 67/16.5/8.25/8.25% if stalled now or last iteration, else 85/7.5/3.75/3.75%."),
    ("R8", _StallPreset,
     "R8 (Table 4): 50/25/12.5/12.5% if stalled now or last iteration, else 87/6.5/3.25/3.25%."),
    ("R9", _StallPreset,
     "R9 (Table 4): 25/37.5/18.75/18.75% if stalled now or last iteration, else 98/1/0.5/0.5%."),
)

#: The preset classes by registered name, each a fixed configuration from :data:`PRESETS`.
PRESET_CLASSES: dict[str, type[ProbabilisticArbiter]] = {
    name: type("RLOnlyArbiter" if name == "rl-only" else f"{name}Arbiter", (base,),
               {"name": name, "params": MappingProxyType(PRESETS[name]), "__doc__": doc,
                "__module__": __name__})
    for name, base, doc in _PRESET_TABLE}
# Module attributes R1Arbiter ... R9Arbiter, RLOnlyArbiter, so that presets pickle by reference.
globals().update({cls.__name__: cls for cls in PRESET_CLASSES.values()})

#: Every registered class: the configurable scheme, then its presets.
ARBITERS: tuple[type[ProbabilisticArbiter], ...] = (ProbabilisticArbiter, *PRESET_CLASSES.values())
