"""The paper's per-run metrics that planning needs (Section 4): phi (Eq. 17) and F (Eq. 16).

A stage whose systems include ``{best: ..., by: F}`` picks the system with the lowest
mean F of an earlier stage (:func:`system_means`); the full Tables 5 and 6 are
:mod:`arbiter_core.results.stats`, built on these. ``CONFIDENCE`` and ``N_BOOT`` are the
defaults of an experiment's ``report.confidence`` and ``report.bootstrap``.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

#: The default interval level of the reports (``report.confidence``).
CONFIDENCE = 0.95
#: The default number of bootstrap resamples (``report.bootstrap``).
N_BOOT = 2000


def phi_of(T: np.ndarray, stalls: np.ndarray) -> float:
    """Eq. 17: mean T over mean sigma (0 when the mean sigma is 0)."""
    ms = float(np.mean(stalls)) if len(stalls) else 0.0
    return float(np.mean(T)) / ms if ms > 0 else 0.0


def fitness(T: np.ndarray, stalls: np.ndarray, phi: float) -> np.ndarray:
    """Eq. 16: F = (T + phi * sigma) / 2."""
    return (np.asarray(T, float) + phi * np.asarray(stalls, float)) / 2.0


def system_means(records: Sequence[Mapping[str, Any]], baselines: Iterable[str] = ()) -> dict[str, dict[str, float]]:
    """Per system label, the mean T, sigma and F of one stage's records (F with the stage's phi,
    which the runs of ``baselines`` do not enter)."""
    T = np.array([float(r["T"]) for r in records])
    S = np.array([float(r["stalls"]) for r in records])
    pool = np.array([r["system"] not in set(baselines) for r in records], dtype=bool)
    F = fitness(T, S, phi_of(T[pool], S[pool]))
    out: dict[str, dict[str, float]] = {}
    for label in dict.fromkeys(r["system"] for r in records):
        idx = [i for i, r in enumerate(records) if r["system"] == label]
        out[label] = {"T": float(T[idx].mean()), "stalls": float(S[idx].mean()), "F": float(F[idx].mean())}
    return out
