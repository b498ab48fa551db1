"""Per-run figures an arbiter declares, so that records and reports name them generically.

An arbiter lists its figures in :attr:`~arbiter_core.Arbiter.figures`. An experiment's
every run record carries each figure any of its arbiters declares (null in the runs of
the others); Table 5 and a sweep's rows report them under their headings; a sweep's
rows as ``<name>_pct`` (100 x the mean over the runs). Nothing above the core names one.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class RunFigure:
    """One per-run figure, a share in [0, 1] or None where undefined.

    ``name`` is its field in the run's record; ``heading`` what tables and plots call it;
    ``source``, when given, is the :class:`~arbiter_core.episode.EpisodeResult` attribute it
    is for this arbiter's runs (e.g. ``difference_rate_stall``: the chosen != alpha share of
    stall iterations), else :meth:`~arbiter_core.Arbiter.statistics` reports it. A figure
    whose source is a field of every record already (``mu_rate``) is read from that field
    and not written twice."""

    name: str
    heading: str
    source: str | None = None

    def as_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def of(cls, data: Mapping[str, Any]) -> "RunFigure":
        """A figure from its :meth:`as_json` (``experiment.json`` records them)."""
        return cls(str(data["name"]), str(data.get("heading") or data["name"]), data.get("source"))


def figures_json(figures: Mapping[str, Sequence[RunFigure]]) -> dict[str, list[dict[str, Any]]]:
    """Per system label, its arbiter's figures as ``experiment.json`` records them."""
    return {label: [f.as_json() for f in fs] for label, fs in figures.items()}


def figures_of(data: Mapping[str, Any] | None) -> dict[str, tuple[RunFigure, ...]]:
    """:func:`figures_json` read back: per system label, its figures."""
    return {str(label): tuple(RunFigure.of(f) for f in fs) for label, fs in (data or {}).items()}
