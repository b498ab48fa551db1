"""The first compile, paid once in the background: the warm-up's marker, lock and process.

numba compiles the fused episode loops (:mod:`arbiter_core.fused`) the first time a process
needs them: tens of seconds on an empty cache. With ``ARBITER_COMPILE=background`` (the
default; :func:`arbiter_core.kernels.settle`) a process that finds them missing from the
cache runs its episodes on the numpy oracles, which give the same bits, and starts one
warm-up process (``python -m arbiter_core.warmup``) that compiles them into the cache. Files
in the cache directory tell the processes where the warm-up stands:

* ``arbiter-warm-up.lock``: held (``flock``) by the warm-up while it compiles, so that one
  process per cache directory compiles, however many workers found the cache cold;
* ``arbiter-fused-<key>.ready``: written when it has finished. ``<key>`` is a digest of the
  installed sources (the core and every plugin package) and of the Python and numba
  versions: an edit or an upgrade warms up again (numba's cache itself is keyed finer);
* ``arbiter-fused-<key>.failed``: written when it failed, with the error: processes then
  compile in the foreground, where the error shows;
* ``arbiter-warm-up.log``: the warm-up's output.

The warm-up runs at a lower priority (``nice`` 10) in its own session; it outlives the
command that started it by what is left of its compile (one to two minutes of one core on an idle machine) and
then exits.
"""
from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import os
import subprocess
import sys
import threading
from collections.abc import Iterator
from typing import Any
from importlib import metadata
from pathlib import Path

from .discovery import ENTRY_POINT_GROUP

try:
    import fcntl
except ImportError:         # no flock (Windows): every process compiles in the foreground
    fcntl = None            # type: ignore[assignment]

LOCK = "arbiter-warm-up.lock"
#: The environment variable that hands the warm-up the lock its starter took (a file descriptor).
LOCK_FD = "ARBITER_WARM_UP_LOCK_FD"
LOG = "arbiter-warm-up.log"
_KEY: list[str] = []


def source_key() -> str:
    """A digest of what the compiled loops are made from: the sources of the core and of
    every package that registers plugins, and the Python and numba versions (once per process)."""
    if not _KEY:
        digest = hashlib.sha1(sys.version.encode())
        with contextlib.suppress(metadata.PackageNotFoundError):
            digest.update(metadata.version("numba").encode())
        roots = {Path(__file__).resolve().parent}
        for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
            with contextlib.suppress(ImportError, ValueError, AttributeError):
                spec = importlib.util.find_spec(ep.module.split(".")[0])
                roots.update(Path(p).resolve() for p in (spec.submodule_search_locations or ()))
        for root in sorted(roots):
            for path in sorted(root.rglob("*.py")):
                digest.update(str(path.relative_to(root.parent)).encode())
                digest.update(path.read_bytes())
        _KEY.append(digest.hexdigest()[:16])
    return _KEY[0]


def marker(cache: Path, outcome: str) -> Path:
    """The file that says the warm-up for these sources ended with ``outcome`` (ready, failed)."""
    return cache / f"arbiter-fused-{source_key()}.{outcome}"


def state_marked(cache: Path) -> str | None:
    """The outcome a warm-up for these sources left in ``cache`` (ready, failed), or None."""
    for outcome in ("ready", "failed"):
        if marker(cache, outcome).exists():
            return outcome
    return None


def state(cache: Path) -> str:
    """Where the warm-up of ``cache`` stands: ``ready``, ``failed``, ``warming`` (a process
    holds the lock) or ``cold`` (none has run for these sources). Without ``flock``:
    ``ready`` (the process compiles for itself)."""
    if fcntl is None:
        return "ready"
    outcome = state_marked(cache)
    if outcome is None:
        with holding(cache) as held:
            if not held:
                return "warming"
        outcome = state_marked(cache)           # it may have finished since the first look
    return outcome or "cold"


@contextlib.contextmanager
def holding(cache: Path) -> Iterator[bool]:
    """The warm-up lock of ``cache`` if free (yields True, held within the block), else False;
    True at once in a warm-up handed the lock by its starter (:func:`start`)."""
    if os.environ.get(LOCK_FD):
        with open(int(os.environ.pop(LOCK_FD)), "a"):        # closing it releases the lock
            yield True
        return
    cache.mkdir(parents=True, exist_ok=True)
    with open(cache / LOCK, "a") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def finish(cache: Path, error: str | None = None) -> None:
    """Write the warm-up's outcome for these sources (atomically)."""
    path = marker(cache, "ready" if error is None else "failed")
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    tmp.write_text("" if error is None else error + "\n")
    os.replace(tmp, path)


def claim(cache: Path) -> Any:
    """The warm-up lock of ``cache``, taken (an open file to hand to :func:`start`), or None
    when a warm-up holds it or has already finished for these sources."""
    if fcntl is None or state_marked(cache) is not None:
        return None
    cache.mkdir(parents=True, exist_ok=True)
    fh = open(cache / LOCK, "a")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        return None
    if state_marked(cache) is not None:        # it finished since the first look
        fh.close()
        return None
    return fh


def start(cache: Path, lock: Any) -> None:
    """Start the warm-up process for ``cache``, handing it ``lock`` (from :func:`claim`: no
    other process sees the cache cold in between), and say so in one line on stderr."""
    env = {**os.environ, "ARBITER_COMPILE": "foreground", "ARBITER_KERNELS": "numba", "ARBITER_FUSED": "1",
           "NUMBA_CACHE_DIR": str(cache), LOCK_FD: str(lock.fileno())}
    with open(cache / LOG, "a") as log, lock:
        proc = subprocess.Popen([sys.executable, "-m", "arbiter_core.warmup"], env=env, stdin=subprocess.DEVNULL,
                                stdout=log, stderr=log, start_new_session=True, pass_fds=(lock.fileno(),))
    threading.Thread(target=proc.wait, daemon=True).start()     # reaped when it ends, however long we live
    sys.stderr.write(f"arbiter: compiling the fused episode loop into {cache} in the background (pid {proc.pid},"
                     " once, a minute or two); until then episodes run on the numpy kernels, with the same results"
                     " (ARBITER_COMPILE=foreground compiles here instead)\n")
    sys.stderr.flush()
