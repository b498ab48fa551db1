"""An experiment's output directory: experiment.json, runs.jsonl and traces/.

:func:`prepare_output` creates or reopens it, :class:`RunWriter` appends each run's
record and trace as it arrives, :func:`read_runs` reads the records back.
"""
from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import shutil
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.experiments.model import Experiment
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments.provenance import differences
from arbiter_core.experiments.tasks import RunResult
from arbiter_core.figures import figures_json
from arbiter_core.trace import SCALARS, trace_columns

#: Version of the output directory layout (experiment.json, runs.jsonl, traces/).
FORMAT = 1
RUNS_FILE = "runs.jsonl"
META_FILE = "experiment.json"
TRACE_DIR = "traces"
LOCK_FILE = ".arbiter.lock"


def trace_name(rid: str) -> str:
    """File name (under ``traces/``) of a run's trace."""
    return hashlib.sha1(rid.encode()).hexdigest()[:20] + ".npz"


def compact_trace(res: Any, uses_concentrations: bool) -> dict[str, np.ndarray]:
    """A run's trace in compact columns (float32, int8, bool): enough to draw its
    trajectory, antibody choices and concentration timeline, S1 per antibody (Eq. 6),
    the initial paratope (from which Eq. 14 replays P over time), the closed doors at
    each iteration's start (``doors_closed``, iterations x doors, where the world tells
    them) and the end state (``end_time``, ``end_pose``, ``end_doors_closed``)."""
    c = trace_columns(res.trace)
    out = {k: c[k].astype(np.int8 if k in ("dominant", "alpha", "chosen") else
                          bool if k in ("stalled", "collided") else np.float32) for k in SCALARS}
    out["final_paratope"] = np.asarray(res.final_paratope, dtype=np.float32)
    n = len(c["time"])
    if uses_concentrations and n and c["concentrations"] is not None:
        out["concentrations"] = c["concentrations"].astype(np.float32)
    if n and c["S1"] is not None:
        out["S1"] = c["S1"].astype(np.float32)
    if getattr(res, "initial_paratope", None) is not None:
        out["initial_paratope"] = np.asarray(res.initial_paratope, dtype=np.float64)
    if n and c["doors_closed"] is not None:
        out["doors_closed"] = c["doors_closed"].reshape(n, -1)
    if getattr(res, "final_pose", None) is not None:
        out["end_time"] = np.float32(res.T)
        out["end_pose"] = np.asarray(res.final_pose, dtype=np.float32)
        if res.final_doors_closed is not None:
            out["end_doors_closed"] = np.asarray(res.final_doors_closed, dtype=bool)
    return out


# -- the output directory ----------------------------------------------------------------------

def read_runs(path: Path, *, repair: bool = False) -> list[dict[str, Any]]:
    """The records of a runs.jsonl, first one per run_id kept, in run-id order (the
    order runs finished in is not part of the results: every statistic is over this order).

    A last line without its newline (the writer was killed mid-line) is ignored;
    with ``repair`` it is also cut off the file so appending can go on.
    """
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return []
    end = data.rfind(b"\n") + 1
    if end < len(data) and repair:
        with open(path, "r+b") as fh:
            fh.truncate(end)
    records: list[dict[str, Any]] = []
    seen: set[str] = set()
    for lineno, line in enumerate(data[:end].split(b"\n"), 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except ValueError:
            raise ArbiterInputError(f"{path}:{lineno}: not a JSON record") from None
        if not isinstance(rec, dict) or "run_id" not in rec:
            raise ArbiterInputError(f"{path}:{lineno}: expected a JSON object with a run_id")
        if rec["run_id"] in seen:
            continue
        seen.add(rec["run_id"])
        records.append(rec)
    return sorted(records, key=lambda r: str(r["run_id"]))


class RunWriter:
    """Appends results to runs.jsonl, one line per run, flushed as each arrives.

    A run's trace (``traces/<hash>.npz``) is written (atomically, by rename)
    before its line, so every recorded run has its trace. A run_id already
    written is ignored: an executor that reran a task cannot duplicate it.
    ``last`` is the record last written, as its line holds it.
    """

    def __init__(self, out_dir: Path, seen: Iterable[str] = ()):
        self.out_dir = out_dir
        self.seen = set(seen)
        self.last: dict[str, Any] | None = None
        (out_dir / TRACE_DIR).mkdir(parents=True, exist_ok=True)
        self._fh = open(out_dir / RUNS_FILE, "a", encoding="utf-8")

    def write(self, result: RunResult) -> bool:
        """Write one run's trace and record; False (nothing written) for a run already there."""
        rec = result.record.as_json()
        if rec["run_id"] in self.seen:
            return False
        if result.trace is not None and rec.get("trace"):
            target = self.out_dir / rec["trace"]
            tmp = target.with_suffix(".tmp")
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **result.trace)
            os.replace(tmp, target)
        self._fh.write(json.dumps(rec, separators=(",", ":")) + "\n")
        self._fh.flush()
        self.seen.add(rec["run_id"])
        self.last = rec
        return True

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> "RunWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class OutputSnapshot:
    """What an output directory held before a run touched it, so that a run that fails
    before its first record can leave it as it found it (:meth:`restore`): a directory it
    created goes (with the parents it created), files it created go, and experiment.json
    gets its old bytes back."""

    def __init__(self, out_dir: Path):
        self.out_dir = Path(out_dir)
        top = self.out_dir
        while not top.parent.exists() and top.parent != top:
            top = top.parent
        self.created = None if self.out_dir.exists() else top   # the first directory a run would create
        self.names = set() if self.created else {p.name for p in self.out_dir.iterdir()} \
            if self.out_dir.is_dir() else set()
        meta = self.out_dir / META_FILE
        self.meta = meta.read_bytes() if self.created is None and meta.is_file() else None

    def restore(self) -> None:
        """Put the directory back as it was when the snapshot was taken."""
        if self.created is not None:
            shutil.rmtree(self.created, ignore_errors=True)
            return
        if not self.out_dir.is_dir():
            return
        for name in (RUNS_FILE, LOCK_FILE, "summary.json", META_FILE):
            if name not in self.names:
                (self.out_dir / name).unlink(missing_ok=True)
        if TRACE_DIR not in self.names:
            shutil.rmtree(self.out_dir / TRACE_DIR, ignore_errors=True)
        if self.meta is not None:
            (self.out_dir / META_FILE).write_bytes(self.meta)


def run_cell(config: Mapping[str, Any], record: Mapping[str, Any]) -> Mapping[str, Any] | None:
    """The entry of a sweep's ``config["cells"]`` a run belongs to: the one whose ``cell``
    equals the record's ``cell`` (records written before it was recorded: the one whose
    id prefixes the run id, the longest such); ``None`` for a run of no sweep cell."""
    cells = config.get("cells") or []
    cell = record.get("cell")
    if cell is not None:
        return next((c for c in cells if c.get("cell") == cell), None)
    rid = str(record.get("run_id", ""))
    hits = [c for c in cells if rid.startswith(str(c.get("id")) + "/")]
    return max(hits, key=lambda c: len(str(c["id"])), default=None)


def run_config(meta: Mapping[str, Any], record: Mapping[str, Any]) -> dict[str, Any]:
    """The normalized configuration a run ran with: the recorded ``config`` of
    ``experiment.json``, or for a sweep its shared sections with the run's cell's own
    configuration (stages, robot, components, delta, plugins, ...) over them."""
    config = dict(meta.get("config") or {})
    if "cells" not in config:
        return config
    cell = run_cell(config, record)
    if cell is None:
        raise ArbiterInputError(f"run {record.get('run_id')!r}: belongs to no cell of the sweep in {META_FILE}")
    shared = {k: v for k, v in config.items() if k not in ("sweep", "cells")}
    return {**shared, **dict(cell.get("config") or {})}


#: What a recorded configuration may change without changing what its runs produce.
NOT_RESULTS = ("executor", "report", "name", "description")
_ABSENT = object()


def _shown(value: Any) -> str:
    return "absent" if value is _ABSENT else json.dumps(value, default=str)


def _first_difference(a: Any, b: Any, path: str = "") -> str:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b or a[k] != b[k]:
                return _first_difference(a.get(k, _ABSENT), b.get(k, _ABSENT), f"{path}.{k}" if path else str(k))
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            if x != y:
                return _first_difference(x, y, f"{path}[{i}]")
    return f"{path}: {_shown(a)} -> {_shown(b)}"


def _kind(config: Mapping[str, Any]) -> str:
    if "replications" in config:
        return f"{config['replications']} replications"
    if "sweep" in config:
        return f"a sweep of {len(config.get('cells') or [])} cells"
    return "a single experiment"


def config_difference(old: Mapping[str, Any], new: Mapping[str, Any]) -> str:
    """The first difference between two normalized configurations that changes results, as
    ``path: old -> new`` (``absent`` for a key one of them lacks); a sweep against a single
    experiment is said as such, and configurations alike but for what does not change results
    (their recorded fingerprints differ all the same) say that."""
    if _kind(old) != _kind(new):
        return f"{_kind(old)} -> {_kind(new)}"
    a = {k: v for k, v in old.items() if k not in NOT_RESULTS}
    b = {k: v for k, v in new.items() if k not in NOT_RESULTS}
    return _first_difference(a, b) if a != b else "the same settings under another fingerprint"


#: Descriptors of the output locks this process holds; a forked child closes them.
_HELD_LOCKS: set[int] = set()


def _close_inherited_locks() -> None:
    """In a forked child (a worker process): close the inherited lock descriptors, so
    the lock stays with the process that took it and ends when that process ends."""
    for fd in list(_HELD_LOCKS):
        try:
            os.close(fd)
        except OSError:
            pass
    _HELD_LOCKS.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_inherited_locks)


class OutputLock:
    """An exclusive lock on an output directory: ``flock`` on ``DIR/.arbiter.lock``,
    which holds the pid of the process holding it.

    The lock belongs to the open file, which only the process that took it holds
    (forked workers close their copy), so it ends with that process however it ends:
    a later run takes over the directory of a killed one. The file itself stays.
    """

    def __init__(self, out_dir: Path):
        self.path = Path(out_dir) / LOCK_FILE
        self._fd: int | None = None

    def acquire(self) -> "OutputLock":
        """Take the lock, or raise ArbiterInputError naming the holder's pid."""
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise ArbiterInputError(f"{self.path.parent}: cannot write the output directory: "
                                    f"{exc.strerror or exc}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
            os.close(fd)
            if exc.errno in (errno.EWOULDBLOCK, errno.EACCES, errno.EAGAIN):
                raise ArbiterInputError(f"{self.path.parent}: in use by another arbiter run (pid {holder}); "
                                        f"wait for it to end, or --out another directory") from None
            raise
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        self._fd = fd
        _HELD_LOCKS.add(fd)
        return self

    def release(self) -> None:
        if self._fd is not None:
            _HELD_LOCKS.discard(self._fd)
            os.close(self._fd)  # closing the descriptor ends the flock
            self._fd = None

    def __enter__(self) -> "OutputLock":
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def check_output(out_dir: Path) -> None:
    """Refuse, before anything is written, an ``out_dir`` that cannot become a results
    directory: a file, an unwritable place, or an existing directory holding other
    things but no ``experiment.json`` (so not ours)."""
    if out_dir.exists() and not out_dir.is_dir():
        raise ArbiterInputError(f"{out_dir}: exists and is not a directory; --out expects a directory")
    if out_dir.is_dir():
        if not os.access(out_dir, os.W_OK | os.X_OK):
            raise ArbiterInputError(f"{out_dir}: cannot write the output directory: permission denied")
        ours = {META_FILE, RUNS_FILE, TRACE_DIR, LOCK_FILE}
        if not (out_dir / META_FILE).exists() and not (out_dir / RUNS_FILE).exists():
            others = sorted(p.name for p in out_dir.iterdir() if p.name not in ours)
            if others:
                raise ArbiterInputError(
                    f"{out_dir}: is not an arbiter results directory (no {META_FILE}, and it holds "
                    f"{', '.join(others[:3])}{', ...' if len(others) > 3 else ''}); --out expects a new or "
                    f"empty directory, or one an earlier run wrote")
        return
    parent = out_dir.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise ArbiterInputError(f"{out_dir}: cannot create the output directory: {parent} is not writable")


def make_output_dir(out_dir: Path) -> None:
    """``mkdir -p out_dir``, an OSError as one ArbiterInputError line."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ArbiterInputError(f"{out_dir}: cannot create the output directory: {exc.strerror or exc}") from None


def prepare_output(exp: Experiment, out_dir: Path, *, force: bool = False,
                   provenance: Mapping[str, Any] | None = None) -> list[dict[str, Any]]:
    """Create or reopen ``out_dir``; return the records already there.

    An existing directory whose recorded configuration differs in anything that
    changes results, or whose recorded ``provenance`` (:mod:`arbiter_core.experiments.provenance`)
    differs from this one, is refused unless ``force``, which discards its results; one
    without a finished run is simply taken over by the new configuration.
    """
    check_output(out_dir)
    meta_path = out_dir / META_FILE
    runs_path = out_dir / RUNS_FILE
    if meta_path.exists():
        try:
            old = json.loads(meta_path.read_text(encoding="utf-8"))
        except ValueError:
            old = None
        if not isinstance(old, dict) or old.get("fingerprint") != exp.fingerprint:
            if not force and read_runs(runs_path):
                diff = ""
                if isinstance(old, dict) and isinstance(old.get("config"), dict):
                    diff = f" ({config_difference(old['config'], exp.config)})"
                raise ArbiterInputError(
                    f"{out_dir}: holds results of a different configuration{diff}; "
                    f"use --force to discard them, or --out another directory")
            _discard(out_dir)
        elif provenance is not None and old.get("provenance") is not None:
            changed = differences(old["provenance"], provenance)
            if changed and not force and read_runs(runs_path):
                raise ArbiterInputError(
                    f"{out_dir}: holds results made with other versions ({'; '.join(changed)}); "
                    f"use --force to discard them and rerun, or --out another directory")
            if changed:
                _discard(out_dir)
    elif runs_path.exists():
        if not force and read_runs(runs_path):
            raise ArbiterInputError(f"{out_dir}: has a {RUNS_FILE} but no {META_FILE}; "
                                    f"use --force to discard it, or --out another directory")
        _discard(out_dir)
    make_output_dir(out_dir)
    meta = {"format": FORMAT, "name": exp.name, "fingerprint": exp.fingerprint,
            "config_file": str(exp.path) if exp.path else None, "config": exp.config,
            "antibodies": list(exp.antibodies), "antigens": list(exp.antigens),
            "uses_concentrations": exp.uses_concentrations, "figures": figures_json(exp.figures),
            "baselines": sorted(getattr(exp, "baselines", ()))}
    if provenance is not None:
        meta["provenance"] = dict(provenance)
    tmp = meta_path.with_suffix(".tmp")
    tmp.write_text(json.dumps(meta, indent=2, default=str) + "\n", encoding="utf-8")
    os.replace(tmp, meta_path)
    return read_runs(runs_path, repair=True)


def _discard(out_dir: Path) -> None:
    for name in (RUNS_FILE, META_FILE, "summary.json"):
        (out_dir / name).unlink(missing_ok=True)
    shutil.rmtree(out_dir / TRACE_DIR, ignore_errors=True)
