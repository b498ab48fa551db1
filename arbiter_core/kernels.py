"""Which kernels run the hot path: compiled (numba, the default) or numpy (the oracle).

``ARBITER_KERNELS`` chooses, once per process, when this module is first imported:
``numba`` (default) runs the compiled kernels of :func:`idiotypic` below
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

import numpy as np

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


def _numba_present() -> bool:
    import importlib.util
    return importlib.util.find_spec("numba") is not None


def check() -> None:
    """Raise :class:`ArbiterInputError` if ``ARBITER_KERNELS`` holds an unknown value (the
    command line and :func:`~arbiter_core.run_episode` call it first; until then the numpy
    path is in use)."""
    if _BAD is not None:
        raise ArbiterInputError(_BAD)


try:
    _REQUESTED, _BAD = requested(), None
except ArbiterInputError as exc:
    _REQUESTED, _BAD = "numpy", str(exc)
#: The kernels in use in this process: "numba" or "numpy".
KERNELS = "numba" if _REQUESTED == "numba" and _numba_present() else "numpy"
#: True when the compiled kernels run.
COMPILED = KERNELS == "numba"


class _Kernel:
    """A kernel that numba compiles on its first call (numba is imported only then).

    The first call of any kernel of a module replaces every kernel of that module, in
    the module's namespace, by its numba dispatcher, so that kernels calling kernels
    compile, and later calls through the module skip this wrapper."""

    __slots__ = ("fn", "dispatcher")

    def __init__(self, fn: Callable):
        self.fn = fn
        self.dispatcher: Any = None

    def compile(self) -> Any:
        if self.dispatcher is None:
            os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir()))
            import numba
            self.dispatcher = numba.njit(cache=True, nogil=True)(self.fn)
        return self.dispatcher

    def __call__(self, *args: Any) -> Any:
        space = self.fn.__globals__
        for name, value in list(space.items()):
            if isinstance(value, _Kernel):
                space[name] = value.compile()
        return self.compile()(*args)


def jit(fn: Callable) -> Callable:
    """``fn`` as a kernel compiled by numba (nopython, cached on disk) on first call;
    ``fn`` itself on the numpy path."""
    return _Kernel(fn) if COMPILED else fn


@jit
def _first_max(values):
    best = 0
    for i in range(1, len(values)):
        if values[i] > values[best]:
            best = i
    return best


@jit
def idiotypic(P, I, C, dominant, others, b, k1, k2, h, total):
    """:func:`arbiter_core.immune.idiotypic_step` (Eqs. 6-13), same order of operations.

    ``others`` are the presenting antigens other than ``dominant``, ascending. Returns
    (S1, alpha, H, S2, S3, Sg, C(t+1), beta, memory, ok); ok is False when the
    concentrations became NaN or inf."""
    N = P.shape[0]
    S1 = match(P, dominant, others)
    H, S2, S3, Sg, C_next = np.empty(N, dtype=np.bool_), np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    alpha, beta, memory, ok = _network(P, I, C, S1, b, k1, k2, h, total, H, S2, S3, Sg, C_next)
    return S1, alpha, H, S2, S3, Sg, C_next, beta, memory, ok


@jit
def idiotypic_into(P, I, C, dominant, others, b, k1, k2, h, total, C_next):
    """:func:`idiotypic` writing only C(t+1), into ``C_next``: (alpha, beta, memory, ok)
    (returning fewer arrays to Python is most of the saving)."""
    N = P.shape[0]
    S1 = match(P, dominant, others)
    H, S2, S3, Sg = np.empty(N, dtype=np.bool_), np.empty(N), np.empty(N), np.empty(N)
    return _network(P, I, C, S1, b, k1, k2, h, total, H, S2, S3, Sg, C_next)


@jit
def _network(P, I, C, S1, b, k1, k2, h, total, H, S2, S3, Sg, C_next):
    """Eqs. 6 (alpha) to 13 given S1, into the arrays passed: (alpha, beta, memory, ok)."""
    N, L = P.shape
    alpha = _first_max(S1)
    for i in range(N):
        H[i] = S1[i] > 0 and i != alpha
    hb, hk2 = h * b, h * k2
    grown = 0.0
    for i in range(N):
        cc = C[i] * C[alpha] if H[i] else 0.0
        a2 = I[i, 0] * P[alpha, 0]
        a3 = (1.0 - P[i, 0]) * I[alpha, 0]
        for m in range(1, L):
            a2 += I[i, m] * P[alpha, m]
            a3 += (1.0 - P[i, m]) * I[alpha, m]
        S2[i], S3[i] = a2 * cc, a3 * cc
        Sg[i] = S1[i] - k1 * S2[i] + S3[i]
        c = C[i] + hb * Sg[i] - hk2 * C[i]
        C_next[i] = c if (c >= 0.0 or c != c) else 0.0
        grown = C_next[0] if i == 0 else grown + C_next[i]
    memory = 0.0
    if grown > 0 and grown != np.inf:
        keep = 1.0 - hk2
        carried = 0.0
        for i in range(N):
            old = keep * C[i]
            low = old if (old <= C_next[i] or old != old) else C_next[i]
            carried = low if i == 0 else carried + low
            C_next[i] = C_next[i] / grown * total
        memory = carried / grown
    elif grown == 0:
        C_next[:] = total / N
    else:
        return alpha, 0, memory, False
    return alpha, _first_max(C_next), memory, True


@jit
def match(P, dominant, others):
    """S1 of Eq. 6 as :func:`arbiter_core.immune.strength_of_match` computes it."""
    S1 = np.empty(P.shape[0])
    match_into(P, dominant, others, S1)
    return S1


@jit
def match_into(P, dominant, others, S1):
    """:func:`match` into ``S1`` (no new array handed back to Python)."""
    N = P.shape[0]
    for i in range(N):
        S1[i] = 2.0 * P[i, dominant]
        if len(others):
            acc = P[i, others[0]]
            for q in range(1, len(others)):
                acc += P[i, others[q]]
            S1[i] += 0.25 * acc
