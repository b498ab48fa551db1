"""Value types of the immune network: the network itself, a presentation, a selection.

Notation follows the paper: N antibodies (behaviours), L antigens (situations),
paratope P (N x L, the RL scores), idiotope I (N x L, the fixed disallowed
combinations of Table 3) and concentrations C (N).
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np

from .errors import ArbiterInputError
from .validation import check_index

#: Table 3 of the paper: the fixed idiotope matrix, 16 antibodies x 8 antigens.
TABLE3_IDIOTOPE = np.zeros((16, 8))
for _i, _j in [(0, 0), (0, 2), (10, 0), (10, 2), (14, 0), (14, 2), (15, 0), (15, 2)]:
    TABLE3_IDIOTOPE[_i, _j] = 0.5
for _i, _j in [(1, 2), (2, 0), (3, 1), (4, 0), (5, 2), (6, 2), (7, 0), (8, 0), (9, 2),
               (11, 5), (12, 5), (13, 5)]:
    TABLE3_IDIOTOPE[_i, _j] = 1.0
TABLE3_IDIOTOPE.setflags(write=False)
del _i, _j


def default_idiotope(shape: tuple[int, int]) -> np.ndarray:
    """The idiotope of a network given none: a copy of Table 3 for 16 x 8 (the paper's
    antibodies and antigens); for any other shape there is no table to assume, and silent
    zeros would make the idiotypic arbiter RL-only, so it is an input error asking for one."""
    if tuple(shape) != TABLE3_IDIOTOPE.shape:
        n, l = shape
        raise ArbiterInputError(
            f"idiotope: required for a {n} x {l} paratope (Table 3 is the default only for 16 x 8 "
            f"antibodies x antigens); give one: an experiment's idiotope file, or "
            f"idiotope=numpy.zeros(({n}, {l})) for no idiotypic suppression or stimulation")
    return TABLE3_IDIOTOPE.copy()


def as_matrix(name: str, value: Any, shape: tuple[int, int] | None = None,
              low: float | None = None, high: float | None = None) -> np.ndarray:
    """Return ``value`` as a float 2-D array, or raise naming ``name`` and what was expected."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ArbiterInputError(f"{name}: expected a numeric matrix ({exc})") from None
    if arr.ndim != 2 or (shape is not None and arr.shape != shape):
        want = f"{shape[0]} x {shape[1]}" if shape is not None else "2-D"
        raise ArbiterInputError(f"{name}: expected a {want} matrix, got shape {arr.shape}")
    _check_values(name, arr, low, high)
    return arr


def _check_values(name: str, arr: np.ndarray, low: float | None, high: float | None) -> None:
    if not np.all(np.isfinite(arr)):
        raise ArbiterInputError(f"{name}: expected finite values, found NaN or inf")
    if low is not None and arr.size and arr.min() < low:
        raise ArbiterInputError(f"{name}: expected values >= {low}, found {arr.min():g}")
    if high is not None and arr.size and arr.max() > high:
        raise ArbiterInputError(f"{name}: expected values <= {high}, found {arr.max():g}")


class ImmuneNetwork:
    """The state an arbiter works on: paratope P, idiotope I and concentrations C.

    The idiotypic arbiter stores concentrations scaled to sum to N, all starting at
    1.00 as in the paper (Section 3), unless its ``total`` says otherwise;
    :attr:`normalized_concentrations` gives Eq. 13's values.
    ``last_tau`` is the RL score of the most recent :func:`~arbiter_core.reinforce`
    call (``None`` before the first), which is how the RL outcome of the previous
    iteration reaches any arbiter (R6 uses it).

    Without ``idiotope`` the network gets :func:`default_idiotope`: Table 3 for 16 x 8
    (the Pioneer's antibodies and antigens); any other shape needs one given explicitly.
    """

    __slots__ = ("paratope", "idiotope", "concentrations", "last_tau")

    def __init__(self, paratope: Any, idiotope: Any | None = None,
                 concentrations: Any | None = None, *, p_max: float = 1.0):
        P = as_matrix("paratope", paratope, low=0.0, high=p_max)
        if P.shape[0] < 1 or P.shape[1] < 1:
            raise ArbiterInputError(f"paratope: expected at least 1 x 1, got shape {P.shape}")
        if idiotope is None:
            I = default_idiotope(P.shape)
        else:
            I = as_matrix("idiotope", idiotope)
            if I.shape != P.shape:
                raise ArbiterInputError(
                    f"idiotope: expected the paratope's shape {P.shape}, got {I.shape}")
        if concentrations is None:
            C = np.ones(P.shape[0])
        else:
            try:
                C = np.array(concentrations, dtype=float)
            except (TypeError, ValueError) as exc:
                raise ArbiterInputError(f"concentrations: expected numbers ({exc})") from None
            if C.shape != (P.shape[0],):
                raise ArbiterInputError(
                    f"concentrations: expected a vector of length N={P.shape[0]}, got shape {C.shape}")
            _check_values("concentrations", C, 0.0, None)
        self.paratope = P
        self.idiotope = I
        self.concentrations = C
        self.last_tau: float | None = None

    @property
    def n_antibodies(self) -> int:
        """N, the number of antibodies (rows)."""
        return self.paratope.shape[0]

    @property
    def n_antigens(self) -> int:
        """L, the number of antigens (columns)."""
        return self.paratope.shape[1]

    @property
    def normalized_concentrations(self) -> np.ndarray:
        """Eq. 13: each concentration over the sum of all of them."""
        total = self.concentrations.sum()
        return self.concentrations / total if total > 0 else np.full_like(self.concentrations, 1.0 / len(self.concentrations))

    def copy(self) -> "ImmuneNetwork":
        """A deep copy (the arrays are copied)."""
        other = ImmuneNetwork.__new__(ImmuneNetwork)
        other.paratope = self.paratope.copy()
        other.idiotope = self.idiotope.copy()
        other.concentrations = self.concentrations.copy()
        other.last_tau = self.last_tau
        return other

    def __repr__(self) -> str:
        return f"ImmuneNetwork(N={self.n_antibodies}, L={self.n_antigens})"


@dataclass(frozen=True, slots=True)
class Presentation:
    """The antigens presenting in one iteration, and the dominant one (highest priority)."""

    presenting: frozenset[int]
    dominant: int

    def __init__(self, presenting: Iterable[int], dominant: int):
        pres = frozenset(int(j) for j in presenting)
        object.__setattr__(self, "presenting", pres)
        object.__setattr__(self, "dominant", int(dominant))
        if self.dominant not in pres:
            raise ArbiterInputError(
                f"dominant: expected one of the presenting antigens {sorted(pres)}, got {dominant}")

    @classmethod
    def by_priority(cls, presenting: Iterable[int], priorities: "list[int] | tuple[int, ...]") -> "Presentation":
        """The presentation whose dominant antigen is the presenting one of highest priority.

        Ties go to the lower antigen index.
        """
        pres = sorted(set(int(j) for j in presenting))
        if not pres:
            raise ArbiterInputError("presenting: expected at least one presenting antigen")
        missing = [j for j in pres if not 0 <= j < len(priorities)]
        if missing:
            raise ArbiterInputError(f"presenting: antigen {missing[0]} has no priority (priorities for "
                                    f"antigens 0..{len(priorities) - 1} only)")
        dominant = max(pres, key=lambda j: (priorities[j], -j))
        return cls(pres, dominant)

    def validate(self, n_antigens: int) -> None:
        """Raise unless every antigen index lies in 0..L-1: the one check of a presentation
        against a network (:func:`arbiter_core.immune.matching` runs it every iteration)."""
        if min(self.presenting) < 0 or max(self.presenting) >= n_antigens:   # ints since __init__
            for j in sorted(self.presenting):
                check_index("presenting", j, n_antigens, "antigen index")


_NO_RECORD: Mapping[str, Any] = MappingProxyType({})


class Selection(NamedTuple):
    """What an arbiter chose in one iteration.

    ``alpha`` is the antibody of best match to the antigens (Eq. 6); ``chosen`` the
    one that runs (beta for the idiotypic arbiter, Eq. 12; mu when a probabilistic
    arbiter rejects alpha). ``record`` holds whatever else the arbiter wants logged.
    """

    alpha: int
    chosen: int
    record: Mapping[str, Any] = _NO_RECORD

    @property
    def differs(self) -> bool:
        """True when chosen != alpha: an idiotypic difference, or a mu selection."""
        return self.chosen != self.alpha
