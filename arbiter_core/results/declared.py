"""The per-run figures a results directory's arbiters declared, read back for its reports.

``experiment.json`` records, per system label, the figures its arbiter declares
(:attr:`arbiter_core.Arbiter.figures`; in a sweep, per cell). A directory written before
it did falls back to the figures the registered arbiter of that name declares now.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from arbiter_core.figures import RunFigure, figures_of
from arbiter_core.registry import get_registry


def declared_figures(holder: Mapping[str, Any], config: Mapping[str, Any]) -> dict[str, tuple[RunFigure, ...]]:
    """Per system label of ``config`` (a normalized configuration), its figures: those
    ``holder`` (``experiment.json``, or a sweep's cell entry) records, else those the
    registered arbiter of the system declares (nothing for an arbiter not registered)."""
    if "figures" in holder:
        return figures_of(holder["figures"])
    registry = get_registry()
    out: dict[str, tuple[RunFigure, ...]] = {}
    for label, system in (config.get("systems") or {}).items():
        name = (system or {}).get("arbiter")
        known = name in registry.names("arbiter")
        out[str(label)] = tuple(getattr(registry.get("arbiter", name), "figures", ()) or ()) if known else ()
    return out


def union(per_label: Iterable[Mapping[str, Sequence[RunFigure]]]) -> list[RunFigure]:
    """Every figure of the mappings, once by name (the first declaration), in order of appearance."""
    seen: dict[str, RunFigure] = {}
    for figures in per_label:
        for fs in figures.values():
            for f in fs:
                seen.setdefault(f.name, f)
    return list(seen.values())


def figure_value(record: Mapping[str, Any], figure: RunFigure) -> float | None:
    """A run's value of ``figure`` (its arbiter declares it): the record's field of that
    name, or for a figure not written twice the record field it is (``mu_rate``)."""
    value = record.get(figure.name) if figure.name in record else record.get(figure.source or "")
    return None if value is None else float(value)


def figure_samples(records: Sequence[Mapping[str, Any]], figures: Sequence[RunFigure],
                   declared: Sequence[RunFigure]) -> dict[str, list[float]]:
    """Per figure of ``figures``, the ``<name>_pct`` column: 100 x each run's value where the
    system's arbiter ``declared`` it (empty otherwise), runs without a value left out."""
    own = {f.name for f in declared}
    return {f"{f.name}_pct": [100.0 * v for r in records if (v := figure_value(r, f)) is not None]
            if f.name in own else [] for f in figures}


def headings(figures: Iterable[RunFigure]) -> dict[str, str]:
    """``name -> heading`` of the figures."""
    return {f.name: f.heading for f in figures}
