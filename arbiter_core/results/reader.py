"""Reading a results directory: its ``experiment.json``, its records, each record's
configuration and trace; for the report, ``analyze``, the replay and the HTML page.
"""
from __future__ import annotations

import difflib
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments.output import META_FILE, RUNS_FILE, read_runs, run_config


def load_output(out_dir: str | os.PathLike) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The recorded metadata (``{}`` if absent) and the run records of an output directory."""
    out = Path(out_dir)
    if not out.is_dir():
        raise ArbiterInputError(f"{out}: no such directory")
    runs = out / RUNS_FILE
    if not runs.exists():
        raise ArbiterInputError(f"{out}: no {RUNS_FILE}; expected the output directory of 'arbiter run'")
    meta: dict[str, Any] = {}
    if (out / META_FILE).exists():
        try:
            meta = json.loads((out / META_FILE).read_text(encoding="utf-8"))
        except ValueError:
            raise ArbiterInputError(f"{out / META_FILE}: not valid JSON") from None
    return meta, read_runs(runs)


def load_trace(out: Path, record: Mapping[str, Any]) -> dict[str, np.ndarray] | None:
    """A record's compact trace (``traces/*.npz``), or None when it has none or it cannot be read."""
    name = record.get("trace")
    if not name:
        return None
    try:
        with np.load(out / name) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, KeyError):
        return None


def find_run(records: Sequence[Mapping[str, Any]], query: str, where: str = "") -> Mapping[str, Any]:
    """The record whose run_id is ``query``, or the only one it is a prefix of, or the
    only one containing it; otherwise an :class:`ArbiterInputError` listing candidates."""
    ids = [r["run_id"] for r in records]
    for match in (lambda rid: rid == query, lambda rid: rid.startswith(query), lambda rid: query in rid):
        hits = [r for r in records if match(r["run_id"])]
        if len(hits) == 1:
            return hits[0]
        if len(hits) > 1:
            shown = ", ".join(h["run_id"] for h in hits[:4]) + (", ..." if len(hits) > 4 else "")
            raise ArbiterInputError(f"{where}run id {query!r} matches {len(hits)} runs ({shown}); give more of it")
    close = difflib.get_close_matches(query, ids, n=3, cutoff=0.0)
    hint = f"; closest: {', '.join(close)}" if close else "; there are no runs"
    raise ArbiterInputError(f"{where}no run id {query!r} (exact, prefix or substring){hint}")


@dataclass
class ResultsDir:
    """One results directory read once: metadata, records, and per record its
    configuration (:func:`~arbiter_core.experiments.output.run_config`) and trace."""

    path: Path
    meta: dict[str, Any]
    records: list[dict[str, Any]]

    @classmethod
    def open(cls, out_dir: str | os.PathLike) -> "ResultsDir":
        """Read ``out_dir``, or a one-line error when it is not a results directory."""
        meta, records = load_output(out_dir)
        return cls(Path(out_dir), meta, records)

    @property
    def config(self) -> dict[str, Any]:
        """The recorded normalized configuration (``{}`` without ``experiment.json``)."""
        return dict(self.meta.get("config") or {})

    @property
    def is_sweep(self) -> bool:
        """Whether the directory holds a sweep (its config has cells)."""
        return "sweep" in self.config

    def run_config(self, record: Mapping[str, Any]) -> dict[str, Any]:
        """The configuration the run of ``record`` ran with (its cell's, in a sweep)."""
        return run_config(self.meta, record)

    def trace(self, record: Mapping[str, Any]) -> dict[str, np.ndarray] | None:
        """The compact trace of ``record``'s run, or None."""
        return load_trace(self.path, record)

    def find(self, query: str) -> Mapping[str, Any]:
        """The record of the run ``query`` names (see :func:`find_run`)."""
        return find_run(self.records, query, f"{self.path / RUNS_FILE}: ")
