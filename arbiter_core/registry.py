"""The component registry, built from plugins through pluggy, and the process-wide one.

Plugins are found through the ``arbiter`` entry-point group (:mod:`arbiter_core.discovery`;
built-ins included: they are entry points of this distribution, like any third-party
plugin) and add their components through the :func:`~arbiter_core.hookspecs.arbiter_register`
hook into a :class:`~arbiter_core.catalog.Registry`. An entry-point plugin that fails to
import or whose hook raises is skipped and recorded in :attr:`Registry.failures`
(``arbiter plugins`` lists it); only a lookup of a component it might have provided fails,
saying so. :func:`get_registry` keeps one registry per process and per set of extra plugins.
"""
from __future__ import annotations

import threading
import warnings
from collections.abc import Iterable
from typing import Any

import pluggy

from . import hookspecs
from .catalog import KINDS, REGISTER_HOOK, Entry, Registry, check_params
from .discovery import (AUTOLOAD_HINT, DISTRIBUTION, PluginFailure, distribution_of, load_entry_point_plugins)
from .errors import PluginError, one_line

__all__ = ["DISTRIBUTION", "KINDS", "Entry", "PluginFailure", "Registry", "build_registry", "check_params",
           "get_registry", "make_plugin_manager", "registry_from_plugins", "set_registry"]


def make_plugin_manager() -> pluggy.PluginManager:
    """A plugin manager with arbiter's hookspecs and nothing registered."""
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    return pm


def build_registry(pm: pluggy.PluginManager, *, tolerate: Iterable[str] = (),
                   failures: Iterable[PluginFailure] = ()) -> Registry:
    """Check ``pm``'s hook implementations and let every plugin register its components.

    A plugin named in ``tolerate`` (the entry-point ones) that fails its check or its
    ``arbiter_register`` is unregistered, its components removed and the failure kept
    in the registry's :attr:`~Registry.failures` (and warned about); any other failure
    is a :class:`PluginError`. ``failures`` are earlier ones (plugins that did not load).
    """
    tolerate = set(tolerate)
    failed = list(failures)
    while True:
        try:
            pm.check_pending()
            break
        except pluggy.PluginValidationError as exc:
            name = pm.get_name(exc.plugin)
            if name not in tolerate:
                raise PluginError(f"plugin {name!r}: {exc}") from exc
            pm.unregister(exc.plugin)
            failed.append(PluginFailure(name, distribution_of(name), one_line(exc)))
    registry = Registry(pm, failures=failed)
    for impl in reversed(getattr(pm.hook, REGISTER_HOOK).get_hookimpls()):   # pluggy's call order
        registry.collect(impl.plugin_name, tolerate=impl.plugin_name in tolerate)
    for failure in registry.failures:
        warnings.warn(f"{failure} ({AUTOLOAD_HINT})", stacklevel=2)
    return registry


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


_lock = threading.RLock()   # re-entrant: a plugin's hook may ask for the process-wide registry while one is built
#: The one registry cache: the entry points' registry under (), and with extra plugins under them.
_registries: dict[tuple[Any, ...], Registry] = {}


def get_registry(plugins: Iterable[Any] = ()) -> Registry:
    """The process-wide registry, built from the entry points on first use; with
    ``plugins`` (hashable plugin objects, e.g. modules), the one of the entry points plus
    those, built once per process and per set of plugins."""
    key = tuple(plugins)
    with _lock:
        registry = _registries.get(key)
        if registry is None:
            registry = _registries[key] = registry_from_plugins(key, entry_points=True)
        return registry


def set_registry(registry: Registry | None) -> None:
    """Replace the process-wide registry; ``None`` forgets every registry, so that the next
    use rebuilds it from the entry points."""
    with _lock:
        if registry is None:
            _registries.clear()
        else:
            _registries[()] = registry
