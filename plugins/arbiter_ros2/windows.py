"""The windows of bag time a drive runs in: inside the span every required input covers,
with no gap longer than the bound in any of them (:mod:`.inputs`)."""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError

from .inputs import TIME_TOLERANCE_NS, Series


def gaps(series: Series, lo: int, hi: int, bound_ns: int) -> list[tuple[int, int]]:
    """(from, to) of every gap longer than ``bound_ns`` between consecutive messages that
    overlaps [lo, hi]."""
    t = np.asarray(series.times, dtype=np.int64)
    k = np.flatnonzero(np.diff(t) > bound_ns)
    return [(int(t[i]), int(t[i + 1])) for i in k if t[i + 1] > lo and t[i] < hi]


def span_of(t0: int, start: float | None, end: float | None, first: int, last: int, path: Path,
            skip: bool, warn: Any) -> tuple[int, int]:
    """The window asked for, inside [first, last] (one line if not, or a warning with ``skip``)."""
    lo = first if start is None else t0 + int(round(start * 1e9))
    hi = last if end is None else t0 + int(round(end * 1e9))
    where = f"(every input has messages from {(first - t0) / 1e9:.3f} s to {(last - t0) / 1e9:.3f} s of the bag)"
    if lo < first - TIME_TOLERANCE_NS or hi > last + TIME_TOLERANCE_NS:
        which = f"--start {start:g} s" if lo < first - TIME_TOLERANCE_NS else f"--end {end:g} s"
        if not skip:
            raise ArbiterInputError(f"{path}: {which} is outside the bag {where}; --skip-gaps drives what is inside")
        lo, hi = max(lo, first), min(hi, last)
        if hi > lo:
            warn(f"{which} is outside the bag {where}; driving what is inside")
    if hi <= lo:
        raise ArbiterInputError(f"{path}: the bag window is empty (start {(lo - t0) / 1e9:.3f} s, "
                                f"end {(hi - t0) / 1e9:.3f} s)")
    return lo, hi


def drive_windows(path: Path, required: Mapping[str, Series], t0: int, start: float | None, end: float | None,
                  max_gap: float, skip: bool, warn: Any) -> list[tuple[int, int]]:
    """The windows (start ns, end ns) to drive in (module docstring)."""
    first = max(s.times[0] for s in required.values())
    last = min(s.times[-1] for s in required.values())
    lo, hi = span_of(t0, start, end, first, last, Path(path), skip, warn)
    bound = int(round(max_gap * 1e9))
    holes = sorted((a, b, topic) for topic, s in required.items() for a, b in gaps(s, lo, hi, bound))
    if holes and not skip:
        a, b, topic = holes[0]
        raise ArbiterInputError(f"{path}: {topic} has no message for {(b - a) / 1e9:.3f} s (from "
                                f"{(a - t0) / 1e9:.3f} s to {(b - t0) / 1e9:.3f} s of the bag), longer than "
                                f"--max-gap {max_gap:g} s; --skip-gaps leaves such windows out")
    windows, at = [], lo
    for a, b, _ in holes:
        if a > at:
            windows.append((at, min(a, hi)))
        at = max(at, b)
    if at < hi:
        windows.append((at, hi))
    windows = [w for w in windows if w[1] > w[0]]
    if not windows:
        a, b, topic = holes[0]
        raise ArbiterInputError(f"{path}: no window of the bag is left to drive: every one has a gap longer than "
                                f"--max-gap {max_gap:g} s ({topic} has none from {(a - t0) / 1e9:.3f} s to "
                                f"{(b - t0) / 1e9:.3f} s)")
    for a, b, topic in holes:
        warn(f"{topic} has no message from {(a - t0) / 1e9:.3f} s to {(b - t0) / 1e9:.3f} s of the bag: "
             "that window is left out")
    return windows
