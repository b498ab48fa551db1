"""Parameter sweeps: one experiment file run once per cell of its axes' product.

A file's optional ``sweep`` key maps axis names to a dotted path
(:mod:`arbiter_core.experiments.addressing`) and the values it takes::

    sweep:
      b:  {path: systems.I_D.params.b, values: [10, 40, 80]}
      k1: {path: systems.I_D.params.k1, values: [0.575, 0.65]}

:func:`sweep_from_data` expands the cartesian product of the axes into cells
(``b=10,k1=0.575``, ...), sets each cell's values in a deep copy of the file and
validates every cell as a whole experiment, before anything runs. The result is a
:class:`Sweep`: every cell an :class:`~arbiter_core.experiments.model.Experiment` whose
``cell`` is its coordinates, so its run ids (prefixed with the cell id) and seeds
(derived with the cell) are its own. :func:`~arbiter_core.experiments.experiment.run_experiment`
runs all cells' runs through one executor into one output directory.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

from arbiter_core.experiments.addressing import parse_path, set_value
from arbiter_core.experiments.config import experiment_from_data
from arbiter_core.experiments.model import Experiment
from arbiter_core.experiments.report_keys import BASE_METRICS, FIGURE_SUFFIX, LATER_METRICS, SWEEP_METRICS, target_metrics
from arbiter_core.figures import figures_json
from arbiter_core.experiments.schema import ConfigError, Source, culprit, kind_of, mapping_field, name_field, strip_where
from arbiter_core.errors import ArbiterInputError, did_you_mean

AXIS_KEYS = ("path", "values")
#: First path parts a sweep axis may not address: they are the same for every cell
#: (the sweep itself, names, how runs are executed and reported, the robot whose
#: antibodies and antigens every cell's records and plots share).
FIXED_KEYS = ("sweep", "name", "description", "executor", "report", "plugins", "robot")
def csv_columns(figures: tuple[str, ...] | list[str] = ()) -> tuple[str, ...]:
    """The columns of sweep.csv after the axes, with the declared figures' columns ``figures``
    (``<name>_pct``) after mu."""
    return ("stage", "world", "system", "n", *BASE_METRICS, *figures, *LATER_METRICS)


#: The columns of every sweep.csv after the axes (an axis may not take one of these names).
CSV_COLUMNS = csv_columns()


@dataclass(frozen=True)
class Axis:
    """One sweep axis: its name, the dotted path it sets and the values it takes."""

    name: str
    path: str
    values: tuple[Any, ...]


def format_value(value: Any) -> str:
    """An axis value as written in cell ids and tables: numbers and strings as they
    are, anything else as compact JSON (``{"D1":1}``)."""
    if isinstance(value, str):
        return value
    return json.dumps(value, separators=(",", ":"), sort_keys=True, default=str)


def cell_id(cell: Mapping[str, Any]) -> str:
    """``{"b": 80, "k1": 0.65}`` -> ``b=80,k1=0.65`` (the prefix of the cell's run ids)."""
    return ",".join(f"{k}={format_value(v)}" for k, v in cell.items())


def cell_key(cell: Mapping[str, Any]) -> tuple[tuple[str, str], ...]:
    """A cell's coordinates as ``((axis, value as in cell ids), ...)``: equal for the
    same cell however it was read back (experiment.json or a record's ``cell``)."""
    return tuple((str(k), format_value(v)) for k, v in cell.items())


def cells_of(axes: list[Axis]) -> list[dict[str, Any]]:
    """The cartesian product of the axes' values, the last axis varying fastest."""
    return [dict(zip([a.name for a in axes], combo)) for combo in itertools.product(*(a.values for a in axes))]


@dataclass
class Sweep:
    """A validated sweep: its axes and one experiment per cell, in product order.

    It offers what running and recording need of an experiment (name, fingerprint,
    normalized config, executor, plugins, total runs), so
    :func:`~arbiter_core.experiments.experiment.run_experiment` takes it in place of one.
    """

    name: str
    path: Path | None
    axes: list[Axis]
    cells: list[Experiment] = field(default_factory=list)

    #: What every cell has from the file alone (axes cannot vary them), read from the first cell.
    SHARED = ("plugins", "executor", "report", "robot", "antibodies", "antigens", "base_dir")

    @property
    def base(self) -> Experiment:
        return self.cells[0]

    def __getattr__(self, name: str) -> Any:
        if name in Sweep.SHARED and self.cells:
            return getattr(self.base, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def uses_concentrations(self) -> dict[str, bool]:
        """Per system label, whether it has concentrations in any cell."""
        out: dict[str, bool] = {}
        for c in self.cells:
            for label, uses in c.uses_concentrations.items():
                out[label] = out.get(label, False) or uses
        return out

    @property
    def figures(self) -> dict[str, tuple[Any, ...]]:
        """Per system label, the figures its arbiter declares (in the first cell that has it)."""
        out: dict[str, tuple[Any, ...]] = {}
        for c in self.cells:
            for label, figures in c.figures.items():
                out.setdefault(label, figures)
        return out

    @property
    def total_runs(self) -> int:
        return sum(c.total_runs for c in self.cells)

    @property
    def max_iterations(self) -> int | None:
        """The most iterations the planned runs of every cell can take (None when unknown)."""
        each = [c.max_iterations for c in self.cells]
        return None if any(n is None for n in each) else sum(each)

    @property
    def fingerprint(self) -> str:
        """A hash of the axes and every cell's own fingerprint."""
        key = {"sweep": [[a.name, a.path, list(a.values)] for a in self.axes],
               "cells": [[cell_id(c.cell), c.fingerprint] for c in self.cells]}
        return hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:20]

    @property
    def config(self) -> dict[str, Any]:
        """The normalized configuration: the shared sections, the axes and each cell's
        own normalized configuration (what ``experiment.json`` records)."""
        shared = ("name", "description", "executor", "report")
        return {**{k: self.base.config.get(k) for k in shared},
                "sweep": [{"name": a.name, "path": a.path, "values": list(a.values)} for a in self.axes],
                "cells": [{"id": cell_id(c.cell), "cell": c.cell,
                           "uses_concentrations": dict(c.uses_concentrations),
                           "figures": figures_json(c.figures),
                           "config": {k: v for k, v in c.config.items() if k not in shared}}
                          for c in self.cells]}


def parse_axes(raw: Any, src: Source) -> list[Axis]:
    """The ``sweep`` mapping as axes, checked: names, paths, non-empty distinct values.
    An axis set to null (``--set sweep.k1=null``) is left out."""
    if isinstance(raw, dict):
        raw = {k: v for k, v in raw.items() if v is not None}
    if not isinstance(raw, dict) or not raw:
        src.fail(("sweep",), "expected a mapping of axis name -> {path: DOTTED.PATH, values: [...]}, "
                 "e.g. {b: {path: systems.I_D.params.b, values: [10, 80]}} (no sweep: sweep: null)")
    axes: list[Axis] = []
    seen_paths: dict[tuple[str, ...], str] = {}
    for key, spec in raw.items():
        where = ("sweep", key)
        name = name_field(src, key, where)
        if name in CSV_COLUMNS:
            src.fail(where, f"axis name {name!r} is a column of sweep.csv; choose another name", key=True)
        if not isinstance(spec, dict):
            src.fail(where, f"expected {{path: DOTTED.PATH, values: [...]}}, got {kind_of(spec)}")
        mapping_field(src, spec, where, AXIS_KEYS, required=AXIS_KEYS)
        try:
            parts = parse_path(spec["path"])
        except ArbiterInputError as exc:
            src.fail(where + ("path",), str(exc))
        if parts[0] in FIXED_KEYS:
            src.fail(where + ("path",), f"a sweep cannot vary {parts[0]!r} (the same for every cell: "
                     f"{', '.join(FIXED_KEYS)})")
        if parts in seen_paths:
            src.fail(where + ("path",), f"axis {seen_paths[parts]!r} already sweeps {spec['path']}")
        seen_paths[parts] = name
        values = spec["values"]
        if not isinstance(values, list) or not values:
            src.fail(where + ("values",), f"expected a non-empty list of values, got {kind_of(values)}")
        ids = [format_value(v) for v in values]
        for i, v in enumerate(ids):
            if v in ids[:i]:
                src.fail(where + ("values", i), f"value {v} is listed twice")
        axes.append(Axis(name, spec["path"], tuple(values)))
    return axes


def sweep_from_data(data: dict[str, Any], src: Source, **kwargs: Any) -> Sweep:
    """Validate a parsed file with a ``sweep`` key: the file without it, then every cell.

    ``kwargs`` are those of :func:`~arbiter_core.experiments.config.experiment_from_data`. A
    cell that fails is reported at its axis (``FILE:LINE:COL: sweep.AXIS: value V:
    problem``) when one axis value alone causes the problem, else at the cell.
    """
    axes = parse_axes(data["sweep"], src)
    base = {k: v for k, v in data.items() if k != "sweep"}  # the file without its sweep
    first = experiment_from_data(base, src, **kwargs)  # the file's own problems, located in it
    sweep = Sweep(first.name, kwargs.get("path"), axes)
    names = [a.name for a in axes]
    for i, name in enumerate(first.report.get("sweep_plot_axes") or ()):
        if name not in names:
            src.fail(("report", "sweep_plot_axes", i), f"unknown axis {name!r}{did_you_mean(name, names)} "
                     f"expected one of: {', '.join(names)}")
    for name in first.report.get("sweep_region") or {}:
        if name not in names:
            src.fail(("report", "sweep_region", name), f"unknown axis {name!r}{did_you_mean(name, names)} "
                     f"expected one of: {', '.join(names)}", key=True)

    def cell_data(cell: Mapping[str, Any]) -> dict[str, Any]:
        d = copy.deepcopy(base)
        for axis in axes:
            if axis.name in cell:
                try:
                    set_value(d, parse_path(axis.path), copy.deepcopy(cell[axis.name]))
                except ArbiterInputError as exc:
                    fail_axis(src, axis, cell[axis.name], f"path {axis.path}: {exc}")
        return d

    for cell in cells_of(axes):
        data_of_cell = cell_data(cell)
        try:
            exp = experiment_from_data(data_of_cell, src, **kwargs)
        except ConfigError as exc:
            message = strip_where(str(exc), src.filename)
            axis = culprit(message, src.filename, axes,
                           lambda a: experiment_from_data(cell_data({a.name: cell[a.name]}), src, **kwargs))
            if axis is not None:
                fail_axis(src, axis, cell[axis.name], message)
            raise ConfigError(f"{src.where(('sweep',))}sweep: cell {cell_id(cell)}: {message}") from None
        exp.cell = cell
        sweep.cells.append(exp)
    if kwargs.get("check", True):
        check_figure_columns(src, sweep)
    return sweep


def check_figure_columns(src: Source, sweep: Sweep) -> None:
    """The columns of the figures the sweep's arbiters declare (``<name>_pct``): every
    ``report.targets`` metric must be a sweep metric or one of them, and no axis may take one's name."""
    columns = {f"{f.name}{FIGURE_SUFFIX}" for c in sweep.cells for fs in c.figures.values() for f in fs}
    known = [*SWEEP_METRICS, *sorted(columns)]
    for path, metric in target_metrics(sweep.base.report.get("targets") or {}):
        if metric not in known:
            src.fail(path, f"unknown metric {metric!r}{did_you_mean(str(metric), known)} "
                     f"expected one of: {', '.join(known)}", key=True)
    for axis in sweep.axes:
        if axis.name in columns:
            src.fail(("sweep", axis.name), f"axis name {axis.name!r} is a column of sweep.csv; choose another name",
                     key=True)


def fail_axis(src: Source, axis: Axis, value: Any, message: str) -> NoReturn:
    raise ConfigError(f"{src.where(('sweep', axis.name))}sweep.{axis.name}: value {format_value(value)}: "
                      f"{message}") from None
