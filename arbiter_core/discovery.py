"""Plugin discovery: the ``arbiter`` entry points, and loading them into a plugin manager.

Every plugin, the built-in ones included, is an entry point of group ``arbiter``; this
distribution's own load first. ``ARBITER_DISABLE_PLUGIN_AUTOLOAD=1`` loads only those.
A plugin that fails to import is a :class:`~arbiter_core.errors.PluginError`, or, where
the caller tolerates it, a :class:`PluginFailure` kept for ``arbiter plugins``.
:mod:`arbiter_core.registry` builds the registry from what is loaded here.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from importlib import metadata

import pluggy

from .errors import PluginError, one_line

DISTRIBUTION = "idiotypic-arbiter"
ENTRY_POINT_GROUP = "arbiter"
AUTOLOAD_ENV = "ARBITER_DISABLE_PLUGIN_AUTOLOAD"
#: Told with every failure of a plugin: how to rule the third-party ones out.
AUTOLOAD_HINT = f"{AUTOLOAD_ENV}=1 loads no third-party plugin"


@dataclass(frozen=True)
class PluginFailure:
    """An entry-point plugin that was skipped: its name, distribution and error."""

    plugin: str
    dist: str
    error: str

    def __str__(self) -> str:
        return f"plugin {self.plugin!r} (from {self.dist}) failed and was skipped: {self.error}"


def autoload_enabled() -> bool:
    """Whether third-party entry points load: unless ``ARBITER_DISABLE_PLUGIN_AUTOLOAD``
    is set to a non-empty value other than 0."""
    return os.environ.get(AUTOLOAD_ENV, "") in ("", "0")


def distribution_name(ep: metadata.EntryPoint) -> str:
    """The name of the distribution providing ``ep`` ("?" when unknown)."""
    return ep.dist.name if getattr(ep, "dist", None) is not None else "?"


def installed_entry_points() -> list[metadata.EntryPoint]:
    """Every entry point of the ``arbiter`` group, as installed (none if metadata fails)."""
    try:
        return list(metadata.entry_points(group=ENTRY_POINT_GROUP))
    except Exception:  # noqa: BLE001 - only used to name a plugin's distribution
        return []


def distribution_of(plugin: str) -> str:
    """The distribution whose entry point is named ``plugin`` ("?" for a plugin given directly)."""
    for ep in installed_entry_points():
        if ep.name == plugin:
            return distribution_name(ep)
    return "?"


def is_third_party(plugin: str) -> bool:
    """True if ``plugin`` is an entry point of a distribution other than this one."""
    return any(ep.name == plugin and distribution_name(ep) != DISTRIBUTION for ep in installed_entry_points())


def entry_points_to_load(autoload: bool = True) -> list[metadata.EntryPoint]:
    """The ``arbiter`` entry points to load, this distribution's first.

    The same entry point seen twice (one distribution on two path entries) loads
    once; one name provided by two distributions is an error naming both.
    """
    chosen: dict[str, metadata.EntryPoint] = {}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        dist = distribution_name(ep)
        if not autoload and dist != DISTRIBUTION:
            continue
        prev = chosen.get(ep.name)
        if prev is None:
            chosen[ep.name] = ep
        elif distribution_name(prev) != dist:
            raise PluginError(
                f"plugin name {ep.name!r} (entry point group {ENTRY_POINT_GROUP!r}) is provided by both "
                f"{distribution_name(prev)} and {dist}; rename one of the entry points")
    return sorted(chosen.values(), key=lambda e: (distribution_name(e) != DISTRIBUTION, e.name))


def load_entry_point_plugins(pm: pluggy.PluginManager, *, autoload: bool | None = None,
                             failures: list[PluginFailure] | None = None) -> list[str]:
    """Register every plugin of the ``arbiter`` entry-point group with ``pm``; return their names.

    With ``autoload`` false (default: :func:`autoload_enabled`) only this distribution's
    own entry points load. A plugin that fails to import is a :class:`PluginError`, or,
    given a ``failures`` list, recorded there and skipped.
    """
    if autoload is None:
        autoload = autoload_enabled()
    loaded: list[str] = []
    for ep in entry_points_to_load(autoload):
        dist = distribution_name(ep)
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
