"""The component registry and plugin discovery.

Plugins are found through the ``arbiter`` entry-point group (built-ins included:
they are entry points of this distribution, like any third-party plugin) and add
their components through the :func:`~arbiter_core.hookspecs.arbiter_register`
hook. ``ARBITER_DISABLE_PLUGIN_AUTOLOAD=1`` loads only this distribution's own
entry points. An entry-point plugin that fails to import or whose hook raises is
skipped and recorded in :attr:`Registry.failures` (``arbiter plugins`` lists it);
only a lookup of a component it might have provided fails, saying so.
"""
from __future__ import annotations

import inspect
import os
import threading
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import pluggy

from . import hookspecs
from .errors import (ArbiterInputError, DuplicateComponentError, PluginError, UnknownComponentError, did_you_mean,
                     one_line)
from .interfaces import AntigenDetector, Antibody, Arbiter, Reinforcer, RobotSpec, Sensor

DISTRIBUTION = "idiotypic-arbiter"
ENTRY_POINT_GROUP = "arbiter"
AUTOLOAD_ENV = "ARBITER_DISABLE_PLUGIN_AUTOLOAD"

#: Kinds whose components are classes with a ``name``, and the base each must derive from.
CLASS_KINDS: dict[str, type | None] = {
    "arbiter": Arbiter,
    "antibody": Antibody,
    "detector": AntigenDetector,
    "sensor": Sensor,
    "reinforcer": Reinforcer,
    "executor": None,
}
KINDS = ("arbiter", "antibody", "detector", "sensor", "reinforcer", "robot", "world", "choice_rule",
         "world_format", "executor")


@dataclass(frozen=True)
class Entry:
    """One registered component: what it is and which plugin provided it."""

    kind: str
    name: str
    obj: Any
    plugin: str
    description: str = ""


@dataclass(frozen=True)
class PluginFailure:
    """An entry-point plugin that was skipped: its name, distribution and error."""

    plugin: str
    dist: str
    error: str

    def __str__(self) -> str:
        return f"plugin {self.plugin!r} (from {self.dist}) failed and was skipped: {self.error}"


class Registry:
    """Components of every kind, keyed by name; filled by the ``arbiter_register`` hook."""

    def __init__(self, plugin_manager: pluggy.PluginManager | None = None):
        self.plugin_manager = plugin_manager
        self._entries: dict[str, dict[str, Entry]] = {k: {} for k in KINDS}
        self._current_plugin = "<direct>"
        #: Entry-point plugins skipped because they failed to load or register.
        self.failures: list[PluginFailure] = []

    def failure_note(self) -> str:
        """``""``, or a note naming the failed plugins (which may have provided a
        missing component) and how to turn third-party plugins off."""
        if not self.failures:
            return ""
        names = ", ".join(f"{f.plugin!r} ({f.error})" for f in self.failures)
        return (f"; note: plugin {names} failed to load and may provide it (see 'arbiter plugins'; "
                f"{AUTOLOAD_ENV}=1 loads no third-party plugin)")

    # -- adding ---------------------------------------------------------------
    def _add(self, kind: str, name: str, obj: Any, description: str = "") -> None:
        if not isinstance(name, str) or not name:
            raise PluginError(f"plugin {self._current_plugin!r} registered a {kind} without a name")
        table = self._entries[kind]
        if name in table:
            raise DuplicateComponentError(
                f"duplicate {kind} {name!r}: registered by plugin {table[name].plugin!r} "
                f"and again by plugin {self._current_plugin!r}")
        table[name] = Entry(kind, name, obj, self._current_plugin, description)

    def _add_class(self, kind: str, cls: type) -> None:
        base = CLASS_KINDS[kind]
        if not isinstance(cls, type) or (base is not None and not issubclass(cls, base)):
            want = base.__name__ if base else "a class"
            raise PluginError(f"plugin {self._current_plugin!r}: add_{kind} expects a subclass of {want}, got {cls!r}")
        if inspect.isabstract(cls):
            raise PluginError(f"plugin {self._current_plugin!r}: {kind} {cls.__name__} is abstract")
        self._add(kind, getattr(cls, "name", ""), cls, _first_line(cls.__doc__))

    def add_arbiter(self, cls: type[Arbiter]) -> None:
        """Register an :class:`~arbiter_core.Arbiter` subclass under ``cls.name``."""
        self._add_class("arbiter", cls)

    def add_antibody(self, cls: type[Antibody]) -> None:
        """Register an :class:`~arbiter_core.Antibody` subclass under ``cls.name``."""
        self._add_class("antibody", cls)

    def add_detector(self, cls: type[AntigenDetector]) -> None:
        """Register an :class:`~arbiter_core.AntigenDetector` subclass under ``cls.name``."""
        self._add_class("detector", cls)

    def add_sensor(self, cls: type[Sensor]) -> None:
        """Register a :class:`~arbiter_core.Sensor` subclass under ``cls.name``."""
        self._add_class("sensor", cls)

    def add_reinforcer(self, cls: type[Reinforcer]) -> None:
        """Register a :class:`~arbiter_core.Reinforcer` subclass under ``cls.name``."""
        self._add_class("reinforcer", cls)

    def add_executor(self, cls: type) -> None:
        """Register an :class:`~arbiter_core.executor.Executor` subclass under ``cls.name``."""
        self._add_class("executor", cls)

    def add_robot(self, spec: RobotSpec) -> None:
        """Register a :class:`~arbiter_core.RobotSpec` under ``spec.name``."""
        if not isinstance(spec, RobotSpec):
            raise PluginError(f"plugin {self._current_plugin!r}: add_robot expects a RobotSpec, got {spec!r}")
        self._add("robot", spec.name, spec, spec.description)

    def add_world(self, name: str, factory: Callable[..., Any], description: str = "") -> None:
        """Register a world: ``factory(**options)`` returns a fresh Simulation."""
        self._add("world", name, factory, description)

    def add_world_format(self, suffix: str, loader: Callable[..., Any], description: str = "") -> None:
        """Register a loader for world files ending in ``suffix`` (e.g. ``".world"``):
        ``loader(path, **options)`` returns a fresh Simulation. A ``suffix`` ending in
        ``":"`` is a scheme instead: a world ``"irsim:M1"`` calls ``loader("M1", **options)``."""
        self._add("world_format", suffix.lower(), loader, description)

    def add_choice_rule(self, name: str, logits: Callable[..., Any], description: str = "") -> None:
        """Register an arbiter's rule for choosing an alternative to alpha, so that ``arbiter
        analyze`` can fit it to another arbiter's choices: ``logits(zS, zM, d, scale, *, w,
        temperature, recency_sign, similar)`` returns the log-weights of the candidates
        (the memory arbiter's rule is the built-in one, ``memory``)."""
        self._add("choice_rule", name, logits, description)

    # -- looking up -----------------------------------------------------------
    def names(self, kind: str) -> list[str]:
        """Sorted names of every component of ``kind``."""
        return sorted(self._entries[kind])

    def entries(self, kind: str) -> list[Entry]:
        """Every entry of ``kind``, sorted by name."""
        return [self._entries[kind][n] for n in self.names(kind)]

    def entry(self, kind: str, name: str) -> Entry:
        """The entry of ``kind`` named ``name``, or :class:`UnknownComponentError`."""
        if kind not in self._entries:
            raise ArbiterInputError(f"unknown component kind {kind!r}; expected one of {', '.join(KINDS)}")
        try:
            return self._entries[kind][name]
        except (KeyError, TypeError):
            raise UnknownComponentError(kind, str(name), self._entries[kind], note=self.failure_note()) from None

    def get(self, kind: str, name: str) -> Any:
        """The registered class (or spec, or factory) of ``kind`` named ``name``."""
        return self.entry(kind, name).obj

    def create(self, kind: str, name: str, **params: Any) -> Any:
        """Instantiate the component ``name`` of ``kind`` with keyword ``params``.

        An unknown parameter is an :class:`ArbiterInputError` naming it and the
        parameters the component takes.
        """
        cls = self.get(kind, name)
        check_params(f"{kind} {name!r}", cls, params)
        return cls(**params)

    def open_world(self, world: str | os.PathLike, **options: Any) -> Any:
        """A fresh Simulation for a registered world name or a world file path."""
        key = os.fspath(world)
        if key in self._entries["world"]:
            factory = self._entries["world"][key].obj
            check_params(f"world {key!r}", factory, options)
            return factory(**options)
        scheme, sep, inner = key.partition(":")
        if sep and len(scheme) > 1 and f"{scheme.lower()}:" in self._entries["world_format"]:
            loader = self._entries["world_format"][f"{scheme.lower()}:"].obj
            check_params(f"world {key!r}", loader, options)
            return loader(inner, **options)
        suffix = Path(key).suffix.lower()
        if suffix and suffix in self._entries["world_format"]:
            path = Path(key)
            if not path.is_file():
                raise ArbiterInputError(f"{key}: world file not found")
            loader = self._entries["world_format"][suffix].obj
            return loader(path, **options)
        formats = ", ".join(n for n in self.names("world_format") if not n.endswith(":")) or "none"
        schemes = "".join(f"; or {n}<world>" for n in self.names("world_format") if n.endswith(":"))
        raise ArbiterInputError(
            f"unknown world {key!r}{did_you_mean(key, self._entries['world'])} "
            f"(expected a registered world: {', '.join(self.names('world')) or 'none'}; "
            f"or a world file ending in {formats}{schemes}){self.failure_note()}")

    # -- observer hooks -------------------------------------------------------
    def observed(self, hook: str) -> bool:
        """True if some plugin implements the observer ``hook``."""
        pm = self.plugin_manager
        return pm is not None and bool(getattr(pm.hook, hook).get_hookimpls())

    def notify(self, hook: str, **kwargs: Any) -> None:
        """Call every implementation of the observer ``hook``; one that raises is
        reported as a :class:`PluginError` naming its plugin."""
        if self.plugin_manager is None:
            return
        for impl in reversed(getattr(self.plugin_manager.hook, hook).get_hookimpls()):
            try:
                impl.function(*[kwargs[a] for a in impl.argnames])
            except Exception as exc:  # noqa: BLE001 - reported by plugin name
                hint = f" ({AUTOLOAD_ENV}=1 loads no third-party plugin)" \
                    if self._is_third_party(impl.plugin_name) else ""
                raise PluginError(
                    f"plugin {impl.plugin_name!r} failed in {hook}: {type(exc).__name__}: {exc}{hint}") from exc

    def _is_third_party(self, plugin: str) -> bool:
        return any(ep.name == plugin and _dist_name(ep) != DISTRIBUTION for ep in _safe_entry_points())

    def _forget(self, plugin: str) -> None:
        """Drop every component ``plugin`` registered (it failed half-way)."""
        for table in self._entries.values():
            for name in [n for n, e in table.items() if e.plugin == plugin]:
                del table[name]

    def as_table(self) -> list[tuple[str, str, str, str]]:
        """(kind, name, plugin, description) for every component, for ``arbiter plugins``."""
        return [(e.kind, e.name, e.plugin, e.description) for k in KINDS for e in self.entries(k)]


def _first_line(doc: str | None) -> str:
    return (doc or "").strip().splitlines()[0] if (doc or "").strip() else ""


def check_params(what: str, target: Callable[..., Any], params: dict[str, Any]) -> None:
    """Raise :class:`ArbiterInputError` if ``params`` has a key ``target`` does not accept."""
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return
    accepted = [p.name for p in sig.parameters.values()
                if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name != "self"]
    if any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values()):
        return
    for key in params:
        if key not in accepted:
            raise ArbiterInputError(
                f"{what}: unknown parameter {key!r}{did_you_mean(key, accepted)} "
                f"(expected one of: {', '.join(accepted) or 'none'})")


# -- plugin discovery -----------------------------------------------------------

def make_plugin_manager() -> pluggy.PluginManager:
    """A plugin manager with arbiter's hookspecs and nothing registered."""
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    return pm


def _dist_name(ep: metadata.EntryPoint) -> str:
    return ep.dist.name if getattr(ep, "dist", None) is not None else "?"


def _entry_points(autoload: bool = True) -> list[metadata.EntryPoint]:
    """The ``arbiter`` entry points to load, this distribution's first.

    The same entry point seen twice (one distribution on two path entries) loads
    once; one name provided by two distributions is an error naming both.
    """
    chosen: dict[str, metadata.EntryPoint] = {}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        dist = _dist_name(ep)
        if not autoload and dist != DISTRIBUTION:
            continue
        prev = chosen.get(ep.name)
        if prev is None:
            chosen[ep.name] = ep
        elif _dist_name(prev) != dist:
            raise PluginError(
                f"plugin name {ep.name!r} (entry point group {ENTRY_POINT_GROUP!r}) is provided by both "
                f"{_dist_name(prev)} and {dist}; rename one of the entry points")
    return sorted(chosen.values(), key=lambda e: (_dist_name(e) != DISTRIBUTION, e.name))


def load_entry_point_plugins(pm: pluggy.PluginManager, *, autoload: bool | None = None,
                             failures: list[PluginFailure] | None = None) -> list[str]:
    """Register every plugin of the ``arbiter`` entry-point group with ``pm``; return their names.

    With ``autoload`` false (default: unless ``ARBITER_DISABLE_PLUGIN_AUTOLOAD`` is
    set to a non-empty value other than 0) only this distribution's own entry points load.
    A plugin that fails to import is a :class:`PluginError`, or, given a ``failures``
    list, recorded there and skipped.
    """
    if autoload is None:
        autoload = os.environ.get(AUTOLOAD_ENV, "") in ("", "0")
    loaded: list[str] = []
    for ep in _entry_points(autoload):
        dist = _dist_name(ep)
        if pm.get_plugin(ep.name) is not None or pm.is_blocked(ep.name):
            continue
        try:
            plugin = ep.load()
        except Exception as exc:  # noqa: BLE001 - reported by plugin name
            if failures is None:
                raise PluginError(f"plugin {ep.name!r} (from {dist}) failed to load: "
                                  f"{type(exc).__name__}: {exc}") from exc
            failures.append(PluginFailure(ep.name, dist, f"{type(exc).__name__}: {one_line(exc)}"))
            continue
        try:
            pm.register(plugin, name=ep.name)
        except pluggy.PluginValidationError as exc:
            if failures is None:
                raise PluginError(f"plugin {ep.name!r} (from {dist}): {exc}") from exc
            failures.append(PluginFailure(ep.name, dist, one_line(exc)))
            continue
        loaded.append(ep.name)
    return loaded


def build_registry(pm: pluggy.PluginManager, *, tolerate: Iterable[str] = (),
                   failures: list[PluginFailure] | None = None) -> Registry:
    """Check ``pm``'s hook implementations and let every plugin register its components.

    A plugin named in ``tolerate`` (the entry-point ones) that fails its check or its
    ``arbiter_register`` is unregistered, its components removed and the failure kept
    in the registry's :attr:`~Registry.failures`; any other failure is a :class:`PluginError`.
    """
    tolerate = set(tolerate)
    failed = list(failures or [])
    dists = {ep.name: _dist_name(ep) for ep in _safe_entry_points()}
    while True:
        try:
            pm.check_pending()
            break
        except pluggy.PluginValidationError as exc:
            name = pm.get_name(exc.plugin)
            if name not in tolerate:
                raise PluginError(f"plugin {name!r}: {exc}") from exc
            pm.unregister(exc.plugin)
            failed.append(PluginFailure(name, dists.get(name, "?"), one_line(exc)))
    registry = Registry(pm)
    for impl in reversed(pm.hook.arbiter_register.get_hookimpls()):
        registry._current_plugin = impl.plugin_name
        try:
            impl.function(register=registry)
        except Exception as exc:  # noqa: BLE001 - reported by plugin name
            if impl.plugin_name not in tolerate:
                if isinstance(exc, (DuplicateComponentError, PluginError)):
                    raise
                raise PluginError(f"plugin {impl.plugin_name!r} failed in arbiter_register: "
                                  f"{type(exc).__name__}: {exc}") from exc
            registry._forget(impl.plugin_name)
            pm.unregister(name=impl.plugin_name)
            failed.append(PluginFailure(impl.plugin_name, dists.get(impl.plugin_name, "?"),
                                        f"arbiter_register raised {type(exc).__name__}: {one_line(exc)}"))
    registry._current_plugin = "<direct>"
    registry.failures = failed
    for failure in failed:
        warnings.warn(f"{failure} ({AUTOLOAD_ENV}=1 loads no third-party plugin)", stacklevel=2)
    return registry


def _safe_entry_points() -> list[metadata.EntryPoint]:
    try:
        return list(metadata.entry_points(group=ENTRY_POINT_GROUP))
    except Exception:  # noqa: BLE001 - only used to name a failed plugin's distribution
        return []


def registry_from_plugins(plugins: Iterable[Any], *, entry_points: bool = False) -> Registry:
    """A registry built from explicit plugin objects (and the entry points, if asked:
    one of those that fails is skipped and recorded, see :func:`build_registry`)."""
    pm = make_plugin_manager()
    failures: list[PluginFailure] = []
    loaded = load_entry_point_plugins(pm, failures=failures) if entry_points else []
    for i, plugin in enumerate(plugins):
        name = getattr(plugin, "__name__", None) or f"plugin-{i}"
        try:
            pm.register(plugin, name=name)
        except pluggy.PluginValidationError as exc:
            raise PluginError(f"plugin {name!r}: {exc}") from exc
    return build_registry(pm, tolerate=loaded, failures=failures)


_lock = threading.Lock()
_registry: Registry | None = None


def get_registry() -> Registry:
    """The process-wide registry, built from the entry points on first use."""
    global _registry
    with _lock:
        if _registry is None:
            pm = make_plugin_manager()
            failures: list[PluginFailure] = []
            loaded = load_entry_point_plugins(pm, failures=failures)
            _registry = build_registry(pm, tolerate=loaded, failures=failures)
        return _registry


def set_registry(registry: Registry | None) -> None:
    """Replace the process-wide registry (``None``: rebuild from entry points on next use)."""
    global _registry
    with _lock:
        _registry = registry
