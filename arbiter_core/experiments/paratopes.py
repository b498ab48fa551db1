"""Initial paratopes: the shipped D1-D3, CSV files, generated sets and name globs.

A generated paratope set ``G: {random: {count: n, low: a, high: b, seed: s}}``
defines the paratopes G0 .. G(n-1); Gi is an N x L matrix (the robot's antibodies
x antigens) drawn uniformly in [a, b] by ``numpy.random.default_rng([s, i])``, so
each member depends only on (s, i, a, b, N, L), not on the count. This extends the
paper's D1-D3 ("initially random ... between 0.50 and 0.75", Section 3).
"""
from __future__ import annotations

import fnmatch
import hashlib
import math
import re
from collections.abc import Iterable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError, unknown
from arbiter_core.experiments.model import Experiment, fingerprint
from arbiter_core.experiments.schema import Source, integer_field, mapping_field, name_field, number_field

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


BUILTIN_PARATOPES = ("D1", "D2", "D3")
GENERATED_KEYS = ("count", "low", "high", "seed")
#: The most members a generated set may have: each is a paratope of the plan, listed by name
#: (as many runs as the default --max-runs at one run each).
MAX_GENERATED = 100_000


def builtin_paratope_path(name: str) -> Path:
    """The shipped CSV of paratope set ``name`` (D1, D2 or D3)."""
    try:
        ref = resources.files("arbiter_core").joinpath("data", "paratopes", f"{name}.csv")
        return Path(str(ref))
    except (ModuleNotFoundError, TypeError):  # pragma: no cover - editable installs
        return Path(__file__).parents[1] / "data" / "paratopes" / f"{name}.csv"


def load_builtin_paratope(name: str) -> np.ndarray:
    """One of the shipped initial paratopes D1, D2, D3 (16 x 8, values in [0.50, 0.75])."""
    if name not in BUILTIN_PARATOPES:
        raise ArbiterInputError(unknown("paratope", name, BUILTIN_PARATOPES))
    return read_matrix(builtin_paratope_path(name))


def read_matrix(path: Path) -> np.ndarray:
    """A numeric CSV (comma or whitespace separated, ``#`` comments) as a 2-D float array."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ArbiterInputError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ArbiterInputError(f"{path}: cannot read: {exc}") from None
    rows = []
    for lineno, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        cells = [c for c in re.split(r"[,\s;]+", line) if c]
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise ArbiterInputError(f"{path}:{lineno}: expected numbers separated by commas, got {line!r}") from None
        for column, (cell, value) in enumerate(zip(cells, rows[-1]), 1):
            if not math.isfinite(value):
                raise ArbiterInputError(f"{path}:{lineno}: column {column}: expected a finite number, got {cell!r}")
        if rows and len(rows[-1]) != len(rows[0]):
            raise ArbiterInputError(f"{path}:{lineno}: expected {len(rows[0])} values per row "
                                    f"like the first row, got {len(rows[-1])}")
    if not rows:
        raise ArbiterInputError(f"{path}: no values")
    return np.array(rows, dtype=float)


def matrix_hash(m: np.ndarray | None) -> str | None:
    """The first 16 hex digits of the SHA-256 of a matrix's float64 bytes and shape (None for None)."""
    if m is None:
        return None
    return hashlib.sha256(np.ascontiguousarray(m, dtype="<f8").tobytes() + str(m.shape).encode()).hexdigest()[:16]


def generated_set(src: Source, key: Any, value: dict, p_max: float) -> dict[str, dict[str, Any]]:
    """The normalized config entries of a generated paratope set ``key: {random: {...}}``
    (its members' matrices are drawn by :func:`draw_generated`, with the robot's shape)."""
    path_ = ("paratopes", key)
    prefix = name_field(src, key, path_)
    spec = mapping_field(src, mapping_field(src, value, path_, ("random",), required=("random",))["random"],
                    path_ + ("random",), GENERATED_KEYS, required=("count", "seed"))
    rpath = path_ + ("random",)
    count = integer_field(src, spec["count"], rpath + ("count",), minimum=1)
    if count > MAX_GENERATED:
        src.fail(rpath + ("count",), f"expected at most {MAX_GENERATED:,} members of a generated set, got {count:,}")
    seed = integer_field(src, spec["seed"], rpath + ("seed",), minimum=0)
    low = number_field(src, spec.get("low", PAPER_LOW), rpath + ("low",), minimum=0.0)
    high = number_field(src, spec.get("high", PAPER_HIGH), rpath + ("high",), minimum=low)
    if high > p_max:
        src.fail(rpath + ("high",), f"expected a number <= p_max = {p_max:g}, got {high:g}")
    rand = {"count": count, "low": low, "high": high, "seed": seed}
    return {n: {"source": f"random:{prefix}", "random": rand, "index": i, "sha256": None}
            for i, n in enumerate(generated_names(prefix, count))}


def draw_generated(exp: Experiment, shape: tuple[int, int]) -> None:
    """Draw the generated paratopes with the robot's N x L, record their SHA-256 in
    the normalized config and refresh the fingerprint."""
    entries = {n: e for n, e in exp.config["paratopes"].items() if "random" in e}
    for pname, entry in entries.items():
        r = entry["random"]
        mat = generate_paratope(r["seed"], entry["index"], r["low"], r["high"], shape)
        exp.paratopes[pname] = mat
        entry["sha256"] = matrix_hash(mat)
    if entries:
        exp.fingerprint = fingerprint(exp.config)

