"""Which kernels run the hot path: compiled (numba, the default) or numpy (the oracle).

``ARBITER_KERNELS`` chooses, once per process, when this module is first imported:
``numba`` (default) runs the compiled kernels of :mod:`arbiter_core.immune_kernels`
and ``arbiter_maze.kernels``; ``numpy`` runs the plain numpy/Python code they were
written from, which stays the reference: both give bit-identical results (see
docs/assumptions.md, "Compiled kernels"). When numba cannot be imported the numpy
path runs and :data:`KERNELS` says so.

numba's on-disk cache goes to ``$NUMBA_CACHE_DIR`` when the user set it, else to
``$XDG_CACHE_HOME/arbiter/numba`` (``~/.cache/arbiter/numba``): never the source
tree or a results directory. A process compiles (or loads from that cache) each
kernel once, on first use.
"""
from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import ArbiterInputError

#: The values ``ARBITER_KERNELS`` accepts.
CHOICES = ("numba", "numpy")


def cache_dir() -> Path:
    """Where numba keeps compiled kernels: $NUMBA_CACHE_DIR, else the user cache directory."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "arbiter" / "numba"


def requested() -> str:
    """The kernels ``ARBITER_KERNELS`` asks for (``numba`` when unset)."""
    value = os.environ.get("ARBITER_KERNELS", "").strip().lower() or "numba"
    if value not in CHOICES:
        raise ArbiterInputError(f"ARBITER_KERNELS: expected one of {', '.join(CHOICES)}, got {value!r}")
    return value


def _load_numba() -> Any:
    os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir()))
    try:
        import numba
    except ImportError:
        return None
    return numba


_numba = _load_numba() if requested() == "numba" else None
#: The kernels in use in this process: "numba" or "numpy".
KERNELS = "numba" if _numba is not None else "numpy"
#: True when the compiled kernels run.
COMPILED = KERNELS == "numba"


def jit(fn: Callable) -> Callable:
    """``fn`` compiled by numba (nopython, cached on disk, compiled on first call);
    ``fn`` itself on the numpy path."""
    if _numba is None:
        return fn
    return _numba.njit(cache=True, nogil=True)(fn)
