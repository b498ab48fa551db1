"""Reading an experiment file: the file, its ``--set`` overrides, and one experiment or a sweep.

:func:`load_experiment` reads and validates the whole file (every arbiter created with
its parameters, every world opened once) and raises a one-line
:class:`~arbiter_core.experiments.schema.ConfigError` with ``file:line:column: path: message``
on the first problem; an error an override causes names the ``--set`` instead.
"""
from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from arbiter_core.errors import ArbiterInputError
from arbiter_core.registry import Registry
from arbiter_core.experiments.addressing import apply_overrides
from arbiter_core.experiments.config import experiment_from_data
from arbiter_core.experiments.model import Experiment
from arbiter_core.experiments.replications import replications_from_data
from arbiter_core.experiments.report_keys import no_sweep_report_keys
from arbiter_core.experiments.schema import ConfigError, culprit, parse_yaml, strip_where
from arbiter_core.experiments.sweep import Sweep, sweep_from_data


def load_experiment(path: str | os.PathLike, *, registry: Registry | None = None,
                    check: bool = True, overrides: Iterable[str] = ()) -> Experiment | Sweep:
    """Read, parse and validate an experiment file; see :func:`parse_experiment`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ArbiterInputError(f"{p}: file not found") from None
    except IsADirectoryError:
        raise ArbiterInputError(f"{p}: expected a YAML file, got a directory") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ArbiterInputError(f"{p}: cannot read: {exc}") from None
    return parse_experiment(text, filename=str(p), base_dir=p.parent, default_name=p.stem,
                            registry=registry, check=check, path=p, overrides=overrides)


def parse_experiment(text: str, *, filename: str = "<config>", base_dir: Path | None = None,
                     default_name: str = "experiment", registry: Registry | None = None,
                     check: bool = True, path: Path | None = None, overrides: Iterable[str] = ()) -> Experiment | Sweep:
    """Validate the whole configuration ``text``: an :class:`Experiment`, or for a file
    with a ``sweep`` key a :class:`~arbiter_core.experiments.sweep.Sweep` of them (one per cell).

    ``overrides`` (``PATH=VALUE`` strings, as ``arbiter run --set``) change the parsed
    file before validation; an error they cause names the ``--set``.
    """
    data, src = parse_yaml(text, filename)
    overrides = list(overrides)
    options = dict(base_dir=base_dir, default_name=default_name, registry=registry, check=check, path=path)

    def build(d: Any) -> Any:
        if isinstance(d, dict) and d.get("replications") is not None:
            no_sweep_report_keys(src, {k: v for k, v in d.items() if k != "sweep"})
            return replications_from_data(d, src, **options)
        if isinstance(d, dict) and d.get("sweep") is not None:
            return sweep_from_data(d, src, **options)
        no_sweep_report_keys(src, d)
        return experiment_from_data(d, src, **options)

    if not overrides:
        return build(data)
    try:
        return build(apply_overrides(data, overrides))
    except ConfigError as exc:
        message = str(exc)  # which --set caused it? (the file alone, or one --set alone, may fail the same way)
    found = culprit(message, filename, ["", *overrides],   # "": the file with no override
                    lambda one: build(apply_overrides(data, [one] if one else [])))
    if found == "":
        raise ConfigError(message) from None  # the file's own problem
    where = f"--set {found}" if found is not None else " ".join(f"--set {o}" for o in overrides)
    raise ConfigError(f"{where}: {strip_where(message, filename)}") from None
