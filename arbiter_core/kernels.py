"""The one switch of the hot path: compiled kernels (numba, the default) or their numpy oracles.

A hot function is a :class:`Kernel`: a numpy oracle and a compiled twin that take the same
arguments and give the same bits. Calling the kernel runs the twin when the compiled kernels
are in use and the oracle otherwise; that choice is read here and nowhere else. Tests call
``k.oracle(...)`` and ``k.twin(...)`` directly and compare them. Declare one with::

    def _scan_numpy(...): ...            # the oracle: readable numpy

    @kernel(oracle=_scan_numpy)
    def scan(...): ...                   # the twin's source: loops numba compiles

A kernel written as scalar loops is its own oracle (``@kernel`` without one): CPython runs
the source, numba compiles it. A twin may call other kernels (it then calls their twins) and
helper functions marked :func:`jitable` (plain Python everywhere else); nothing else of
Python's.

``ARBITER_KERNELS`` chooses once per process, when this module is first imported: ``numba``
(default) or ``numpy``; ``ARBITER_FUSED`` (``1``, default, or ``0``) whether an episode whose
every component offers a compiled part runs as one compiled loop (:mod:`arbiter_core.fused`)
with the compiled kernels. Any other value is an input error (:func:`check`). Without numba the
numpy path runs and :data:`KERNELS` says so. numba is imported, and a twin compiled or loaded
from numba's on-disk cache, on its first call. The cache is ``$NUMBA_CACHE_DIR`` when the
user set it, else ``$XDG_CACHE_HOME/arbiter/numba`` (``~/.cache/arbiter/numba``): never the
source tree or a results directory.

The first compile of the fused loops takes tens of seconds. ``ARBITER_COMPILE`` chooses who
pays it: ``background`` (the default) lets :func:`settle`, at the start of each episode,
run the numpy oracles (the same bits) while one background process (:mod:`arbiter_core.warmup`,
one per cache directory, under a lock there) compiles the fused loops into the cache, and
take the fused path from the first episode after it finished; ``foreground`` compiles in the
process that first needs a kernel, as numba does.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import types
import weakref
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

from .errors import ArbiterInputError

#: The values ``ARBITER_KERNELS`` accepts.
CHOICES = ("numba", "numpy")
#: The values ``ARBITER_COMPILE`` accepts.
COMPILE_CHOICES = ("background", "foreground")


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


def numba_present() -> bool:
    """Whether numba can be imported (without importing it)."""
    import importlib.util
    return importlib.util.find_spec("numba") is not None


def check() -> None:
    """Raise :class:`ArbiterInputError` if ``ARBITER_KERNELS`` holds an unknown value (the
    command line and :func:`~arbiter_core.run_episode` call it first; until then the numpy
    path is in use)."""
    if _BAD is not None:
        raise ArbiterInputError(_BAD)


def fused_requested() -> bool:
    """Whether ``ARBITER_FUSED`` asks for the fused path (``1``, the default) or not (``0``)."""
    value = os.environ.get("ARBITER_FUSED", "").strip() or "1"
    if value not in ("0", "1"):
        raise ArbiterInputError(f"ARBITER_FUSED: expected 0 or 1, got {value!r}")
    return value == "1"


def compile_requested() -> str:
    """Who compiles the fused loops the first time (``ARBITER_COMPILE``): ``background``
    (the default) or ``foreground``."""
    value = os.environ.get("ARBITER_COMPILE", "").strip().lower() or "background"
    if value not in COMPILE_CHOICES:
        raise ArbiterInputError(f"ARBITER_COMPILE: expected one of {', '.join(COMPILE_CHOICES)}, got {value!r}")
    return value


try:
    _REQUESTED, _FUSED, _BAD = requested(), fused_requested(), None
    compile_requested()
except ArbiterInputError as exc:
    _REQUESTED, _FUSED, _BAD = "numpy", False, str(exc)
#: The kernels in use in this process: "numba" or "numpy".
KERNELS = "numba" if _REQUESTED == "numba" and numba_present() else "numpy"
#: True when the compiled kernels run.
COMPILED = KERNELS == "numba"
#: True when episodes whose every component offers a compiled part run as one compiled loop
#: (:mod:`arbiter_core.fused`): with the compiled kernels, unless ``ARBITER_FUSED=0``.
FUSED = COMPILED and _FUSED

#: The numba dispatchers made so far, by source function and the bindings it uses (a helper
#: is compiled once).
_DISPATCHERS: dict[tuple, Any] = {}
#: Every kernel declared, so that :func:`running` can send their calls elsewhere.
_KERNELS: "weakref.WeakSet[Kernel]" = weakref.WeakSet()
#: What :func:`running` forces, innermost last: (kernels, fused); empty for the process's own.
_FORCED: list[tuple[str, bool]] = []
#: What :func:`settle` found: whether the oracles stand in while the fused loops compile
#: elsewhere, whether that is settled for good, and whether this process started the warm-up.
_TIER = {"oracles": False, "settled": False, "spawned": False}


def jitable(fn: Callable) -> Callable:
    """Mark ``fn`` (scalar code numba can compile) as callable from a twin; elsewhere it is
    ``fn`` itself, called as plain Python."""
    fn.__arbiter_jitable__ = True      # type: ignore[attr-defined]
    return fn


def _callee(value: Any) -> Callable | None:
    """The Python source a twin calls for ``value``: a kernel's twin source or a jitable helper."""
    if isinstance(value, Kernel):
        return value.source
    return value if getattr(value, "__arbiter_jitable__", False) else None


def _bound(source: Callable, bindings: Mapping[str, Any], seen: set | None = None) -> set[str]:
    """The names of ``bindings`` that ``source`` calls, directly or through what it calls."""
    seen = set() if seen is None else seen
    if source in seen:
        return set()
    seen.add(source)
    used: set[str] = set()
    for name in source.__code__.co_names:
        if name in bindings:
            used.add(name)
            value = bindings[name]
        else:
            value = source.__globals__.get(name)
        fn = _callee(value)
        if fn is not None:
            used |= _bound(fn, bindings, seen)
    return used


def _fingerprint(source: Callable, bindings: Mapping[str, Any], out: Any, seen: set) -> None:
    """Feed ``out`` (a hash) with what the compiled code of ``source`` depends on: its code,
    the constants it reads from its module, and the same for everything it calls."""
    if source in seen:
        return
    seen.add(source)
    code = source.__code__
    out.update(f"{source.__module__}.{source.__qualname__}".encode())
    out.update(code.co_code)
    out.update(repr([c for c in code.co_consts if not isinstance(c, types.CodeType)]).encode())
    for name in code.co_names:
        value = bindings[name] if name in bindings else source.__globals__.get(name)
        fn = _callee(value)
        if fn is not None:
            out.update(f"{name}->".encode())
            _fingerprint(fn, bindings, out, seen)
        elif isinstance(value, (int, float, str, tuple)):     # a constant the source reads (bools are ints)
            out.update(f"{name}={value!r}".encode())


def compiled(source: Callable, bindings: Mapping[str, Any] | None = None) -> Any:
    """numba's dispatcher for ``source`` (a twin's source or a :func:`jitable` helper), in a
    namespace where every kernel and jitable helper it names is compiled too, and each name
    of ``bindings`` it (or anything it calls) uses stands for that binding's kernel or helper:
    that is how parts from different plugins are linked into one compiled loop. The module's
    own namespace is left as it is. Made once per process and source; numba's on-disk cache
    is named after a fingerprint of everything the code depends on, so an edit to any of it
    (a callee in another module too) compiles afresh instead of loading stale code."""
    bindings = bindings or {}
    used = _bound(source, bindings)
    link = {n: bindings[n] for n in used}
    key = (source, tuple(sorted((n, id(v)) for n, v in link.items())))
    hit = _DISPATCHERS.get(key)
    if hit is None:
        os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir()))
        import numba
        space = dict(source.__globals__)
        for name in source.__code__.co_names:
            value = link[name] if name in link else space.get(name)
            fn = _callee(value)
            if fn is not None and fn is not source:
                space[name] = compiled(fn, link)
        digest = hashlib.sha1()
        _fingerprint(source, link, digest, set())
        fn = types.FunctionType(source.__code__, space, source.__name__, source.__defaults__, source.__closure__)
        fn.__qualname__ = f"{source.__qualname__}_{digest.hexdigest()[:12]}"
        fn.__module__, fn.__doc__ = source.__module__, source.__doc__
        hit = _DISPATCHERS[key] = numba.njit(cache=True, nogil=True)(fn)
    return hit


class Kernel:
    """A hot function: its numpy ``oracle`` and its compiled ``twin``, behind the one switch.

    Calling it runs the twin when :data:`COMPILED`, else the oracle. ``source`` is the
    twin's Python source (the oracle too, for a kernel without one of its own).
    """

    def __init__(self, source: Callable, oracle: Callable | None = None):
        self.source = source
        self.oracle = source if oracle is None else oracle
        self._twin: Any = None
        self._run: Callable | None = None
        self.__doc__, self.__name__, self.__qualname__ = source.__doc__, source.__name__, source.__qualname__
        self.__module__, self.__wrapped__ = source.__module__, source
        _KERNELS.add(self)

    @property
    def twin(self) -> Any:
        """The compiled twin (numba's dispatcher; compiled or loaded from the cache on first call)."""
        if self._twin is None:
            if not numba_present():
                raise RuntimeError(f"kernel {self.__qualname__}: numba is not installed, so there is no twin")
            self._twin = compiled(self.source)
        return self._twin

    def __call__(self, *args: Any) -> Any:
        run = self._run
        if run is None:
            twin = _FORCED[-1][0] == "numba" if _FORCED else COMPILED and not _TIER["oracles"]  # the switch
            run = self._run = self.twin if twin else self.oracle
        return run(*args)

    def __repr__(self) -> str:
        return f"<kernel {self.__module__}.{self.__qualname__} ({KERNELS})>"


def kernel(source: Callable | None = None, *, oracle: Callable | None = None) -> Any:
    """Declare a :class:`Kernel`: ``@kernel(oracle=f)`` over the twin's source, or ``@kernel``
    over scalar code that is its own oracle."""
    if source is not None:
        return Kernel(source, oracle)
    return lambda fn: Kernel(fn, oracle)


@contextlib.contextmanager
def running(choice: str, *, fused: bool = True) -> Iterator[None]:
    """Within the block, every kernel called from Python runs its twin (``"numba"``) or its
    oracle (``"numpy"``) whatever ``ARBITER_KERNELS`` says, and episodes take the fused path
    only with ``"numba"`` and ``fused``: a whole simulator or episode under any path in one
    process (tests, benchmarks). Not for concurrent threads."""
    if choice not in CHOICES:
        raise ArbiterInputError(f"kernels: expected one of {', '.join(CHOICES)}, got {choice!r}")
    _FORCED.append((choice, bool(fused)))
    _forget()
    try:
        yield
    finally:
        _FORCED.pop()
        _forget()


def fused_path() -> bool:
    """Whether episodes take the fused path here and now (:data:`FUSED`, or what :func:`running` forces)."""
    if _FORCED:
        return _FORCED[-1][0] == "numba" and _FORCED[-1][1] and numba_present()
    return FUSED and not _TIER["oracles"]


def oracles_standing_in() -> bool:
    """Whether this process runs the numpy oracles because the fused loops are still being
    compiled in the background (:func:`settle`)."""
    return not _FORCED and _TIER["oracles"]


def settle() -> None:
    """Called at the start of an episode (:func:`~arbiter_core.run_episode`): on the fused
    path with ``ARBITER_COMPILE=background``, run the numpy oracles while numba's cache lacks
    the fused loops (:func:`firstrun.state`), starting the background warm-up if no process
    runs it, and the fused path once it has finished (or failed: then this process compiles,
    and shows the error, itself). Nothing while :func:`running` forces a path."""
    if _FORCED or not FUSED or _TIER["settled"]:
        return
    from . import firstrun
    state = "ready" if compile_requested() == "foreground" else firstrun.state(cache_dir())
    oracles = state in ("cold", "warming")
    if state == "cold" and not _TIER["spawned"]:
        lock = firstrun.claim(cache_dir())     # None: another process just took it, or it just finished
        if lock is not None:
            _TIER["spawned"] = True
            firstrun.start(cache_dir(), lock)
    _TIER["settled"] = not oracles
    if oracles != _TIER["oracles"]:
        _TIER["oracles"] = oracles
        _forget()


def _forget() -> None:
    for k in list(_KERNELS):
        k._run = None


def compiled_kernels() -> list[Any]:
    """The numba dispatchers made in this process so far (their ``stats`` tell cache hits)."""
    return list(_DISPATCHERS.values())
