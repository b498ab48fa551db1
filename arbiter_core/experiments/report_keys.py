"""The ``report`` section of an experiment file, and the keys only a sweep may have."""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from arbiter_core.errors import did_you_mean
from arbiter_core.experiments.metrics import CONFIDENCE, N_BOOT
from arbiter_core.experiments.model import StageSpec, SystemSpec
from arbiter_core.experiments.schema import (Path_, Source, fail_unknown, flag_field, integer_field, mapping_field,
                                             kind_of, name_field, number_field)

REPORT_KEYS = ("trajectories", "traces", "plots", "confidence", "bootstrap", "sweep_phi", "targets",
               "sweep_plot_axes", "sweep_region")
#: The keys of ``report`` that only a file with a ``sweep`` may have.
SWEEP_REPORT_KEYS = ("sweep_phi", "targets", "sweep_plot_axes", "sweep_region")
#: How a sweep scores F (Eqs. 16-17): phi from each cell's own stage, or pooled over every cell of the stage.
SWEEP_PHI = ("cell", "stage")
#: The metrics every sweep row has (sweep.csv), before the figures its arbiters declare
#: (``<name>_pct``, :attr:`arbiter_core.Arbiter.figures`) and after them.
BASE_METRICS = ("completed_pct", "T", "stalls", "F", "mu_pct")
LATER_METRICS = ("stall_ratio", "stall_ratio_run", "lockins")
#: The metrics ``report.targets`` may name besides the declared figures' ``<name>_pct``.
SWEEP_METRICS = (*BASE_METRICS, *LATER_METRICS)
#: What names a declared figure's column (checked against the arbiters once they are known).
FIGURE_SUFFIX = "_pct"
TARGET_KEYS = ("system", "stage", "values", "scale", "require", "stages")
#: The keys of one stage's entry under ``report.targets.stages``.
STAGE_TARGET_KEYS = ("values", "require")
#: How a target's term is scaled: by the target itself, or by the metric's spread over the cells.
TARGET_SCALES = ("relative", "spread")


def no_sweep_report_keys(src: Source, data: Any) -> None:
    """``report.sweep_phi`` and ``report.targets`` score a sweep's cells: in a file
    without ``sweep`` they would do nothing, so they are an error there."""
    rep = data.get("report") if isinstance(data, dict) else None
    for key in SWEEP_REPORT_KEYS:
        if isinstance(rep, dict) and key in rep:
            src.fail(("report", key), "only for a file with a sweep (it scores the sweep's cells); "
                     "remove it or add a sweep", key=True)



def plot_axes(src: Source, raw: Any, path: Path_) -> list[str]:
    """``report.sweep_plot_axes``: one or two axis names, drawn first (checked against
    the axes by :func:`arbiter_core.experiments.sweep.sweep_from_data`)."""
    if not isinstance(raw, list) or not 1 <= len(raw) <= 2:
        src.fail(path, f"expected a list of one or two sweep axis names, got {kind_of(raw)} {raw!r}")
    names = [name_field(src, v, path + (i,)) for i, v in enumerate(raw)]
    if len(set(names)) != len(names):
        src.fail(path, f"expected two different axes, got {names[0]!r} twice")
    return names


def sweep_region(src: Source, raw: Any, path: Path_) -> dict[str, list[float]]:
    """``report.sweep_region``: axis name -> [low, high], a closed box of the sweep
    (its names are checked against the axes by :func:`arbiter_core.experiments.sweep.sweep_from_data`)."""
    if not isinstance(raw, dict) or not raw:
        src.fail(path, f"expected a mapping of axis name -> [low, high], got {kind_of(raw)}")
    out: dict[str, list[float]] = {}
    for name, bounds in raw.items():
        where = path + (name,)
        name_field(src, name, where)
        out[str(name)] = bounds_field(src, bounds, where)
    return out


def bounds_field(src: Source, bounds: Any, where: Path_) -> list[float]:
    """A closed range ``[low, high]`` of two numbers with low <= high."""
    if not isinstance(bounds, list) or len(bounds) != 2:
        src.fail(where, f"expected [low, high], got {kind_of(bounds)} {bounds!r}")
    lo, hi = (number_field(src, b, where + (i,)) for i, b in enumerate(bounds))
    if lo > hi:
        src.fail(where, f"expected low <= high, got [{lo:g}, {hi:g}]")
    return [lo, hi]


def targets(src: Source, raw: Any, path: Path_, systems: Mapping[str, SystemSpec],
             stages: Iterable[StageSpec]) -> dict[str, Any]:
    """``report.targets``: the system (and stage) whose sweep rows are scored against
    target values of :data:`SWEEP_METRICS` (see :mod:`arbiter_core.results.sweep_rank`);
    or, with ``stages: {STAGE: {values: ..., require: ...}, ...}`` instead of ``stage``,
    ``values`` and ``require``, one set of targets per stage whose distances add up."""
    m = mapping_field(src, raw, path, TARGET_KEYS, required=("system",))
    system = name_field(src, m["system"], path + ("system",))
    if system not in systems:
        fail_unknown(src, path + ("system",), "system", system, systems)
    names = [s.name for s in stages]
    scale = m.get("scale", "relative")
    if scale not in TARGET_SCALES:
        src.fail(path + ("scale",), f"expected one of: {', '.join(TARGET_SCALES)}, got {kind_of(scale)} {scale!r}")
    if m.get("stages") is not None:
        return {"system": system, "scale": scale, "stages": stage_targets(src, m, path, names, scale)}
    if m.get("values") is None:
        src.fail(path, "missing required key 'values' (or 'stages': targets per stage)")
    stage = None
    if m.get("stage") is not None:
        stage = name_field(src, m["stage"], path + ("stage",))
        if stage not in names:
            fail_unknown(src, path + ("stage",), "stage", stage, names)
    return {"system": system, "stage": stage, "values": target_values(src, m["values"], path + ("values",), scale),
            "scale": scale, "require": require_section(src, m.get("require"), path + ("require",))}


def stage_targets(src: Source, m: Mapping[str, Any], path: Path_, names: list[str],
                  scale: str) -> dict[str, dict[str, Any]]:
    """``report.targets.stages``: stage name -> its ``values`` and ``require``."""
    for key in ("stage", "values", "require"):
        if m.get(key) is not None:
            src.fail(path + (key,), "not beside 'stages' (each stage's entry holds its own values and "
                     "require)", key=True)
    raw = m["stages"]
    if not isinstance(raw, dict) or not raw:
        src.fail(path + ("stages",), f"expected a mapping of stage name -> {{values, require}}, got {kind_of(raw)}")
    out: dict[str, dict[str, Any]] = {}
    for name, entry in raw.items():
        where = path + ("stages", name)
        stage = name_field(src, name, where)
        if stage not in names:
            fail_unknown(src, where, "stage", stage, names)
        e = mapping_field(src, entry, where, STAGE_TARGET_KEYS, required=("values",))
        out[stage] = {"values": target_values(src, e["values"], where + ("values",), scale),
                      "require": require_section(src, e.get("require"), where + ("require",))}
    return out


def target_values(src: Source, vals: Any, path: Path_, scale: str) -> dict[str, float]:
    """``values`` of ``report.targets``: metric -> target (not 0 when ``scale`` is relative)."""
    if not isinstance(vals, dict) or not vals:
        src.fail(path, f"expected a non-empty mapping of metric -> target value, got {kind_of(vals)}")
    values: dict[str, float] = {}
    for metric, target in vals.items():
        if metric not in SWEEP_METRICS and not str(metric).endswith(FIGURE_SUFFIX):
            src.fail(path + (metric,), f"unknown metric {metric!r}{did_you_mean(str(metric), SWEEP_METRICS)} "
                     f"expected one of: {', '.join(SWEEP_METRICS)}, or an arbiter figure's NAME{FIGURE_SUFFIX}",
                     key=True)
        values[metric] = number_field(src, target, path + (metric,))
        if scale == "relative" and values[metric] == 0:
            src.fail(path + (metric,), "expected a target other than 0 (distances are relative "
                     "to it; scale: spread allows 0)")
    return values


def require_section(src: Source, raw: Any, path: Path_) -> dict[str, list[float]]:
    """``report.targets.require``: metric -> [low, high]; a cell outside any range is infeasible."""
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        src.fail(path, f"expected a mapping of metric -> [low, high], got {kind_of(raw)}")
    out: dict[str, list[float]] = {}
    for metric, bounds in raw.items():
        where = path + (metric,)
        if metric not in SWEEP_METRICS and not str(metric).endswith(FIGURE_SUFFIX):
            src.fail(where, f"unknown metric {metric!r}{did_you_mean(str(metric), SWEEP_METRICS)} "
                     f"expected one of: {', '.join(SWEEP_METRICS)}, or an arbiter figure's NAME{FIGURE_SUFFIX}",
                     key=True)
        out[str(metric)] = bounds_field(src, bounds, where)
    return out




def report_section(src: Source, raw: Any, systems: Mapping[str, SystemSpec],
                   stages: Iterable[StageSpec]) -> dict[str, Any]:
    """``report``: trajectories, traces, plots, interval level and resamples, and the sweep keys."""
    rep = mapping_field(src, raw or {}, ("report",), REPORT_KEYS)
    report = {"trajectories": integer_field(src, rep.get("trajectories", 3), ("report", "trajectories"), minimum=0),
              "traces": flag_field(src, rep.get("traces", True), ("report", "traces")),
              "plots": flag_field(src, rep.get("plots", True), ("report", "plots")),
              "confidence": number_field(src, rep.get("confidence", CONFIDENCE), ("report", "confidence"),
                                         positive=True),
              "bootstrap": integer_field(src, rep.get("bootstrap", N_BOOT), ("report", "bootstrap"), minimum=1)}
    if report["confidence"] >= 1:
        src.fail(("report", "confidence"), f"expected a number in (0, 1), got {report['confidence']:g}")
    report["sweep_phi"] = rep.get("sweep_phi", "cell")
    if report["sweep_phi"] not in SWEEP_PHI:
        src.fail(("report", "sweep_phi"), f"expected one of: {', '.join(SWEEP_PHI)}, got {report['sweep_phi']!r}")
    if rep.get("targets") is not None:
        report["targets"] = targets(src, rep["targets"], ("report", "targets"), systems, stages)
    if rep.get("sweep_plot_axes") is not None:
        report["sweep_plot_axes"] = plot_axes(src, rep["sweep_plot_axes"], ("report", "sweep_plot_axes"))
    if rep.get("sweep_region") is not None:
        report["sweep_region"] = sweep_region(src, rep["sweep_region"], ("report", "sweep_region"))
    return report


def target_metrics(targets: Mapping[str, Any]) -> list[tuple[Path_, str]]:
    """Every metric a normalized ``report.targets`` names, with its path in the file."""
    base: Path_ = ("report", "targets")
    parts = [(base + ("stages", st), e) for st, e in (targets.get("stages") or {}).items()] or [(base, targets)]
    return [(where + (key, m), m) for where, entry in parts for key in ("values", "require")
            for m in entry.get(key) or {}]
