"""The :class:`Registry`: every registered component by kind and name, and the observer hooks.

A plugin's ``arbiter_register`` hook fills it (``register.add_arbiter(cls)``, ...);
everything else looks components up in it, creates them with checked parameters, opens
worlds through it, and calls the observer hooks through its plugin manager. It is built
by :mod:`arbiter_core.registry` from the plugins that :mod:`arbiter_core.discovery` found.
"""
from __future__ import annotations

import inspect
import os
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import CodeType, TracebackType
from typing import Any

import pluggy

from .discovery import AUTOLOAD_ENV, AUTOLOAD_HINT, PluginFailure, distribution_of, is_third_party
from .errors import (ArbiterInputError, DuplicateComponentError, PluginError, UnknownComponentError, did_you_mean,
                     one_line)
from .executor import Executor
from .interfaces import AntigenDetector, Antibody, Arbiter, Reinforcer, RobotSpec, Sensor
from .protocols import Simulation

#: Kinds whose components are classes with a ``name``, and the base each must derive from.
CLASS_KINDS: dict[str, type] = {
    "arbiter": Arbiter,
    "antibody": Antibody,
    "detector": AntigenDetector,
    "sensor": Sensor,
    "reinforcer": Reinforcer,
    "executor": Executor,
}
KINDS = ("arbiter", "antibody", "detector", "sensor", "reinforcer", "robot", "world", "world_format", "executor")
#: Who is registering when no plugin's ``arbiter_register`` runs (a direct ``add_*`` call).
DIRECT = "<direct>"
#: The registration hook, which :meth:`Registry.collect` calls plugin by plugin.
REGISTER_HOOK = "arbiter_register"
#: Abbreviations whose full stop does not end a description's first sentence.
ABBREVIATIONS = frozenset({"e.g.", "i.e.", "eq.", "eqs.", "cf.", "vs.", "approx.", "fig.", "ref."})
#: A full stop, question or exclamation mark followed by a space or the end of the text.
SENTENCE_END = re.compile(r"[.!?](?=\s|$)")


@dataclass(frozen=True)
class Entry:
    """One registered component: what it is and which plugin provided it."""

    kind: str
    name: str
    obj: Any
    plugin: str
    description: str = ""


class Registry:
    """Components of every kind, keyed by name; filled by the ``arbiter_register`` hook.

    ``failures`` are the entry-point plugins that were skipped (they failed to load or to
    register); a lookup that finds nothing names them.
    """

    def __init__(self, plugin_manager: pluggy.PluginManager | None = None, *,
                 failures: Iterable[PluginFailure] = ()):
        self.plugin_manager = plugin_manager
        self._entries: dict[str, dict[str, Entry]] = {k: {} for k in KINDS}
        self._registering = DIRECT
        self._failures: list[PluginFailure] = list(failures)

    @property
    def failures(self) -> tuple[PluginFailure, ...]:
        """Entry-point plugins skipped because they failed to load or register."""
        return tuple(self._failures)

    def failure_note(self) -> str:
        """``""``, or a note naming the failed plugins (which may have provided a
        missing component) and how to turn third-party plugins off."""
        if not self._failures:
            return ""
        names = ", ".join(f"{f.plugin!r} ({f.error})" for f in self._failures)
        return (f"; note: plugin {names} failed to load and may provide it (see 'arbiter plugins'; "
                f"{AUTOLOAD_HINT})")

    # -- filling, one plugin at a time -----------------------------------------
    def collect(self, plugin: str, *, tolerate: bool = False) -> None:
        """Run plugin ``plugin``'s ``arbiter_register`` hook (through pluggy) into this
        registry, each component recorded as that plugin's.

        If it raises, what it added is removed again; with ``tolerate`` the plugin is then
        unregistered and kept in :attr:`failures`, otherwise the error propagates (a
        :class:`PluginError` naming the plugin, or the registry's own duplicate error).
        """
        pm = self.plugin_manager
        if pm is None:
            raise PluginError(f"plugin {plugin!r}: a registry without a plugin manager collects nothing")
        others = [p for name, p in pm.list_name_plugin() if name != plugin]
        self._registering = plugin
        try:
            pm.subset_hook_caller(REGISTER_HOOK, others)(register=self)
        except Exception as exc:  # noqa: BLE001 - reported by plugin name
            self._drop(plugin)
            if tolerate:
                pm.unregister(name=plugin)
                self._failures.append(PluginFailure(plugin, distribution_of(plugin),
                                                    f"{REGISTER_HOOK} raised {type(exc).__name__}: {one_line(exc)}"))
                return
            if isinstance(exc, (DuplicateComponentError, PluginError)):
                raise
            raise PluginError(f"plugin {plugin!r} failed in {REGISTER_HOOK}: {type(exc).__name__}: {exc}") from exc
        finally:
            self._registering = DIRECT

    def _drop(self, plugin: str) -> None:
        """Remove every component ``plugin`` registered (it failed half-way)."""
        for table in self._entries.values():
            for name in [n for n, e in table.items() if e.plugin == plugin]:
                del table[name]

    # -- adding ---------------------------------------------------------------
    def _add(self, kind: str, name: str, obj: Any, description: str = "") -> None:
        if not isinstance(name, str) or not name:
            raise PluginError(f"plugin {self._registering!r} registered a {kind} without a name")
        table = self._entries[kind]
        if name in table:
            raise DuplicateComponentError(
                f"duplicate {kind} {name!r}: registered by plugin {table[name].plugin!r} "
                f"and again by plugin {self._registering!r}")
        table[name] = Entry(kind, name, obj, self._registering, description)

    def _add_class(self, kind: str, cls: type) -> None:
        base = CLASS_KINDS[kind]
        if not isinstance(cls, type) or not issubclass(cls, base):
            raise PluginError(f"plugin {self._registering!r}: add_{kind} expects a subclass of {base.__name__}, "
                              f"got {cls!r}")
        if inspect.isabstract(cls):
            raise PluginError(f"plugin {self._registering!r}: {kind} {cls.__name__} is abstract")
        self._add(kind, getattr(cls, "name", ""), cls, first_sentence(cls.__doc__))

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

    def add_executor(self, cls: type[Executor]) -> None:
        """Register an :class:`~arbiter_core.executor.Executor` subclass under ``cls.name``."""
        self._add_class("executor", cls)

    def add_robot(self, spec: RobotSpec) -> None:
        """Register a :class:`~arbiter_core.RobotSpec` under ``spec.name``."""
        if not isinstance(spec, RobotSpec):
            raise PluginError(f"plugin {self._registering!r}: add_robot expects a RobotSpec, got {spec!r}")
        self._add("robot", spec.name, spec, spec.description)

    def add_world(self, name: str, factory: Callable[..., Simulation], description: str = "") -> None:
        """Register a world: ``factory(**options)`` returns a fresh Simulation."""
        self._add("world", name, factory, description)

    def add_world_format(self, suffix: str, loader: Callable[..., Simulation], description: str = "") -> None:
        """Register a loader for world files ending in ``suffix`` (e.g. ``".world"``):
        ``loader(path, **options)`` returns a fresh Simulation. A ``suffix`` ending in
        ``":"`` is a scheme instead: a world ``"irsim:M1"`` calls ``loader("M1", **options)``."""
        self._add("world_format", suffix.lower(), loader, description)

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

    def open_world(self, world: str | os.PathLike, **options: Any) -> Simulation:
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
        """True if some plugin implements the observer ``hook`` (a wrapper counts)."""
        pm = self.plugin_manager
        return pm is not None and bool(getattr(pm.hook, hook).get_hookimpls())

    def notify(self, hook: str, **kwargs: Any) -> None:
        """Call the observer ``hook`` through pluggy (so ``wrapper=True`` and
        ``hookwrapper=True`` implementations run); an implementation that raises is
        reported as a :class:`PluginError` naming its plugin."""
        if self.plugin_manager is None:
            return
        caller = getattr(self.plugin_manager.hook, hook)
        try:
            caller(**kwargs)
        except Exception as exc:  # noqa: BLE001 - reported by plugin name
            plugin = raising_plugin(exc.__traceback__, caller.get_hookimpls())
            if plugin is None:
                names = ", ".join(repr(i.plugin_name) for i in caller.get_hookimpls())
                raise PluginError(f"a plugin ({names}) failed in {hook}: {type(exc).__name__}: {exc}") from exc
            hint = f" ({AUTOLOAD_HINT})" if is_third_party(plugin) else ""
            raise PluginError(f"plugin {plugin!r} failed in {hook}: {type(exc).__name__}: {exc}{hint}") from exc

    def as_table(self) -> list[tuple[str, str, str, str]]:
        """(kind, name, plugin, description) for every component, for ``arbiter plugins``."""
        return [(e.kind, e.name, e.plugin, e.description) for k in KINDS for e in self.entries(k)]


def raising_plugin(tb: TracebackType | None, impls: Sequence[pluggy.HookImpl]) -> str | None:
    """The plugin whose hook implementation raised: the innermost frame of ``tb`` running one
    of ``impls`` (matched by code and, for a method, by its instance), or None."""
    marks: list[tuple[CodeType, object, str]] = []
    for impl in impls:
        fn = inspect.unwrap(impl.function)
        code = getattr(getattr(fn, "__func__", fn), "__code__", None)
        if code is not None:
            marks.append((code, getattr(fn, "__self__", None), impl.plugin_name))
    found = None
    while tb is not None:
        frame = tb.tb_frame
        for code, owner, name in marks:
            if frame.f_code is code and (owner is None or frame.f_locals.get(code.co_varnames[0]) is owner):
                found = name
        tb = tb.tb_next
    return found


def first_sentence(doc: str | None) -> str:
    """The description ``arbiter plugins`` shows: a docstring's first paragraph, on one line,
    up to the end of its first sentence (a full stop after an abbreviation such as "Eq." or
    in a number does not end it)."""
    paragraph = " ".join((doc or "").strip().split("\n\n")[0].split())
    for m in SENTENCE_END.finditer(paragraph):
        word = re.split(r"[\s(\[]", paragraph[:m.end()])[-1].lower()
        if word not in ABBREVIATIONS:
            return paragraph[:m.end()]
    return paragraph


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
