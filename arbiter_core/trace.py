"""An episode's trace: one :class:`IterationRecord` per iteration, or the same as columns.

The plugin path appends records as it steps; the fused loop (:mod:`arbiter_core.fused`) writes
arrays. :class:`TraceRecords` holds both (the records of any iterations stepped in Python, then
the loop's rows) and is a sequence of records to whoever iterates it, building each record
only when asked; :func:`trace_columns` gives the columns of either kind of trace, without
building records from arrays.
"""
from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The per-iteration scalar columns, in IterationRecord's terms.
SCALARS = ("time", "x", "y", "theta", "dominant", "alpha", "chosen", "tau", "stalled", "collided")


@dataclass(frozen=True, slots=True)
class IterationRecord:
    """One iteration, as it happened."""

    index: int
    time: float                      # simulated time at the iteration's start (s)
    pose: tuple[float, float, float]  # pose at the iteration's start
    presenting: tuple[int, ...]
    dominant: int
    alpha: int
    chosen: int
    tau: float
    collided: bool
    stalled: bool                    # a stall antigen presented in this iteration
    concentrations: tuple[float, ...] | None
    S1: tuple[float, ...] | None = None  # Eq. 6 for every antibody, before this iteration's Eq. 14
    doors_closed: tuple[bool, ...] | None = None  # at the iteration's start, where the world tells (DoorStates)


class TraceRecords(Sequence):
    """Records (stepped in Python) followed by columns (a compiled loop's rows): ``f`` (time, x,
    y, theta, tau), ``i`` (presenting as bits, dominant, alpha, chosen, collided, stalled),
    ``C``, ``S1`` and ``doors`` per row; ``C`` and ``doors`` None where not kept."""

    def __init__(self, records: list[IterationRecord], columns: dict[str, Any], n_antigens: int):
        self.records, self.block, self.n_antigens = records, columns, n_antigens
        self._rows = len(columns["f"])

    def __len__(self) -> int:
        return len(self.records) + self._rows

    def _row(self, q: int) -> IterationRecord:
        b = self.block
        f, i = b["f"][q].tolist(), b["i"][q].tolist()
        return IterationRecord(len(self.records) + q, f[0], (f[1], f[2], f[3]),
                               tuple(j for j in range(self.n_antigens) if i[0] >> j & 1), i[1], i[2], i[3], f[4],
                               bool(i[4]), bool(i[5]), None if b["C"] is None else tuple(b["C"][q].tolist()),
                               tuple(b["S1"][q].tolist()), None if b["doors"] is None else tuple(b["doors"][q].tolist()))

    def __getitem__(self, k: Any) -> Any:
        if isinstance(k, slice):
            return [self[q] for q in range(*k.indices(len(self)))]
        q = k + len(self) if k < 0 else k
        if not 0 <= q < len(self):
            raise IndexError("trace index out of range")
        return self.records[q] if q < len(self.records) else self._row(q - len(self.records))

    def __iter__(self) -> Iterator[IterationRecord]:
        yield from self.records
        for q in range(self._rows):
            yield self._row(q)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sequence) and len(self) == len(other) and all(a == b for a, b in zip(self, other))

    __hash__ = None  # type: ignore[assignment]

    def columns(self) -> dict[str, np.ndarray | None]:
        """Every iteration's fields as arrays (float64, int64, bool; None where not kept)."""
        head = trace_columns(self.records)
        b = self.block
        rows = {"time": b["f"][:, 0], "x": b["f"][:, 1], "y": b["f"][:, 2], "theta": b["f"][:, 3],
                "dominant": b["i"][:, 1], "alpha": b["i"][:, 2], "chosen": b["i"][:, 3], "tau": b["f"][:, 4],
                "stalled": b["i"][:, 5].astype(bool), "collided": b["i"][:, 4].astype(bool),
                "concentrations": b["C"], "S1": b["S1"], "doors_closed": b["doors"]}
        if not self.records:
            return rows
        return {k: None if rows[k] is None or head[k] is None else np.concatenate([head[k], rows[k]])
                for k in rows}


def trace_columns(trace: Sequence[IterationRecord]) -> dict[str, np.ndarray | None]:
    """The columns of ``trace`` (a list of records or a :class:`TraceRecords`): ``time``, ``x``,
    ``y``, ``theta``, ``dominant``, ``alpha``, ``chosen``, ``tau``, ``stalled``, ``collided``,
    and ``concentrations``, ``S1``, ``doors_closed`` (None where the records hold none)."""
    if isinstance(trace, TraceRecords):
        return trace.columns()
    n = len(trace)
    out: dict[str, np.ndarray | None] = {
        "time": np.fromiter((r.time for r in trace), float, n),
        "x": np.fromiter((r.pose[0] for r in trace), float, n),
        "y": np.fromiter((r.pose[1] for r in trace), float, n),
        "theta": np.fromiter((r.pose[2] for r in trace), float, n),
        "dominant": np.fromiter((r.dominant for r in trace), np.int64, n),
        "alpha": np.fromiter((r.alpha for r in trace), np.int64, n),
        "chosen": np.fromiter((r.chosen for r in trace), np.int64, n),
        "tau": np.fromiter((r.tau for r in trace), float, n),
        "stalled": np.fromiter((r.stalled for r in trace), bool, n),
        "collided": np.fromiter((r.collided for r in trace), bool, n),
    }
    first = trace[0] if n else None
    for key in ("concentrations", "S1", "doors_closed"):
        kept = first is not None and getattr(first, key) is not None
        out[key] = np.array([getattr(r, key) for r in trace], dtype=bool if key == "doors_closed" else float) \
            .reshape(n, -1) if kept else None
    return out
