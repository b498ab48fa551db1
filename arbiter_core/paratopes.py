"""Generated initial paratopes and paratope name globs.

A generated paratope set ``G: {random: {count: n, low: a, high: b, seed: s}}``
defines the paratopes G0 .. G(n-1); Gi is an N x L matrix (the robot's antibodies
x antigens) drawn uniformly in [a, b] by ``numpy.random.default_rng([s, i])``, so
each member depends only on (s, i, a, b, N, L), not on the count. This extends the
paper's D1-D3 ("initially random ... between 0.50 and 0.75", Section 3).
"""
from __future__ import annotations

import fnmatch
import re
from collections.abc import Iterable

import numpy as np

#: The paper's range of initial paratope values (Section 3), the default of low and high.
PAPER_LOW, PAPER_HIGH = 0.50, 0.75
_GLOB_CHARS = frozenset("*?[")


def generated_names(prefix: str, count: int) -> list[str]:
    """The names of a generated set: ``prefix0 .. prefix{count-1}``."""
    return [f"{prefix}{i}" for i in range(count)]


def generate_paratope(seed: int, index: int, low: float, high: float, shape: tuple[int, int]) -> np.ndarray:
    """Member ``index`` of a generated set: uniform values in [low, high] of ``shape``."""
    return np.random.default_rng([seed, index]).uniform(low, high, size=shape)


def is_glob(name: str) -> bool:
    """Whether a ``runs`` key is an fnmatch pattern (contains ``*``, ``?`` or ``[``)."""
    return any(c in _GLOB_CHARS for c in name)


def natural_key(name: str) -> tuple:
    """Sort key putting G2 before G10: digit runs compare as numbers."""
    return tuple((0, int(part), "") if part.isdigit() else (1, 0, part)
                 for part in re.split(r"(\d+)", name) if part)


def expand_glob(pattern: str, names: Iterable[str]) -> list[str]:
    """The ``names`` matching ``pattern`` (case-sensitive fnmatch), in natural order."""
    return sorted((n for n in names if fnmatch.fnmatchcase(n, pattern)), key=natural_key)
