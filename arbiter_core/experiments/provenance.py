"""What the results were made with: versions of Python, numpy, scipy, the core and the
plugins that provided the components an experiment uses, each plugin with a hash of its
source.

:func:`collect` gathers it for an experiment (or a sweep) and its registry; it is
recorded in ``experiment.json`` and ``summary.json``. :func:`differences` names what
changed between two records, so that resuming into a directory made with other code is
refused; :func:`provenance_lines` prints it at the top of the reports.
"""
from __future__ import annotations

import hashlib
import platform
import sys
from collections.abc import Iterable, Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

#: The distribution of the core (and of the built-in plugins).
CORE_DISTRIBUTION = "idiotypic-arbiter"
CORE_PACKAGE = "arbiter_core"


def source_hash(package: str) -> str | None:
    """sha256 over the ``.py`` files of an imported package (relative path and content,
    in path order), or of a single-module plugin's file; None when it has no file."""
    module = sys.modules.get(package)
    file = getattr(module, "__file__", None)
    if not file:
        return None
    path = Path(file)
    root = path.parent if path.name == "__init__.py" else None
    files = sorted(root.rglob("*.py")) if root is not None else [path]
    digest = hashlib.sha256()
    for f in files:
        if "__pycache__" in f.parts:
            continue
        digest.update(str(f.relative_to(root) if root is not None else f.name).encode() + b"\0")
        digest.update(f.read_bytes() + b"\0")
    return digest.hexdigest()


def _version(dist: str | None) -> str | None:
    if dist is None:
        return None
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _distribution(package: str) -> str | None:
    names = metadata.packages_distributions().get(package) or []
    return names[0] if names else None


def used_components(exp: Any) -> list[tuple[str, str]]:
    """``(kind, name)`` of every component an experiment (or each cell of a sweep) uses:
    its systems' arbiters, its stages' worlds, its robot and the robot's parts."""
    cells = getattr(exp, "cells", None) or [exp]
    used: dict[tuple[str, str], None] = {}
    for cell in cells:
        for system in cell.systems.values():
            used[("arbiter", system.arbiter)] = None
        for stage in cell.stages:
            used[("world", stage.world)] = None
        used[("robot", cell.robot)] = None
    return list(used)


def _entries(registry: Any, used: Iterable[tuple[str, str]]) -> list[Any]:
    """The registry entries of ``used``, with the robot's sensors, detector, antibodies and
    reinforcer; a world file counts as its format's entry."""
    out = []
    for kind, name in used:
        entry = _entry(registry, kind, name)
        if entry is None:
            continue
        out.append(entry)
        if kind == "robot":
            spec = entry.obj
            parts = [("sensor", s) for s in spec.sensors] + [("detector", spec.detector),
                                                              ("reinforcer", spec.reinforcer)]
            parts += [("antibody", a) for a in spec.antibodies]
            out += [e for e in (_entry(registry, k, n) for k, n in parts) if e is not None]
    return out


def _entry(registry: Any, kind: str, name: str) -> Any:
    try:
        return registry.entry(kind, name)
    except Exception:  # noqa: BLE001 - a world file: its format's loader
        if kind == "world":
            suffix = Path(name).suffix.lower()
            try:
                return registry.entry("world_format", suffix)
            except Exception:  # noqa: BLE001 - nothing registered: nothing to record
                return None
        return None


def _package_of(registry: Any, entry: Any) -> str:
    """The top-level package of the plugin that registered ``entry`` (its module's
    package; for a component added directly, the package of the component's class)."""
    pm = getattr(registry, "plugin_manager", None)
    plugin = pm.get_plugin(entry.plugin) if pm is not None else None
    name = getattr(plugin, "__name__", None)
    if not isinstance(name, str):
        name = getattr(entry.obj, "__module__", None) or type(entry.obj).__module__
    return str(name).split(".")[0]


def collect(exp: Any, registry: Any) -> dict[str, Any]:
    """The provenance of ``exp`` run with ``registry``: Python, numpy, scipy and the core
    (version and source hash), and per plugin package that provided a used component its
    distribution, version, source hash and the components it provided."""
    import numpy
    import scipy
    plugins: dict[str, dict[str, Any]] = {}
    for entry in _entries(registry, used_components(exp)):
        row = plugins.get(entry.plugin)
        if row is None:
            package = _package_of(registry, entry)
            dist = _distribution(package)
            row = plugins[entry.plugin] = {"package": package, "distribution": dist, "version": _version(dist),
                                           "source_sha256": source_hash(package), "components": []}
        if f"{entry.kind}:{entry.name}" not in row["components"]:
            row["components"].append(f"{entry.kind}:{entry.name}")
    return {
        "python": platform.python_version(), "numpy": numpy.__version__, "scipy": scipy.__version__,
        "core": {"distribution": CORE_DISTRIBUTION, "version": _version(CORE_DISTRIBUTION),
                 "source_sha256": source_hash(CORE_PACKAGE)},
        "plugins": {name: plugins[name] for name in sorted(plugins)},
    }


def differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """What changed from ``old`` to ``new``, one short phrase each (empty when nothing did)."""
    changes = [f"{key} {old.get(key)} -> {new.get(key)}" for key in ("python", "numpy", "scipy")
               if old.get(key) != new.get(key)]
    changes += _package_changes("core", old.get("core") or {}, new.get("core") or {})
    old_plugins, new_plugins = old.get("plugins") or {}, new.get("plugins") or {}
    for name in sorted(set(old_plugins) | set(new_plugins)):
        if name not in new_plugins:
            changes.append(f"plugin {name} no longer used")
        elif name not in old_plugins:
            changes.append(f"plugin {name} now used")
        else:
            changes += _package_changes(f"plugin {name}", old_plugins[name], new_plugins[name])
    return changes


def _package_changes(what: str, old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    if old.get("version") != new.get("version"):
        return [f"{what} {old.get('version')} -> {new.get('version')}"]
    if old.get("source_sha256") != new.get("source_sha256"):
        return [f"{what} source changed (sha256 {str(old.get('source_sha256'))[:12]} -> "
                f"{str(new.get('source_sha256'))[:12]})"]
    return []


def provenance_lines(prov: Mapping[str, Any] | None) -> list[str]:
    """The provenance as short lines for the top of a report (none when not recorded)."""
    if not prov:
        return []
    core = prov.get("core") or {}
    lines = [f"Python {prov.get('python')}, numpy {prov.get('numpy')}, scipy {prov.get('scipy')}; "
             f"core {core.get('distribution')} {core.get('version')} (source sha256 {str(core.get('source_sha256'))[:12]})"]
    for name, row in (prov.get("plugins") or {}).items():
        dist = row.get("distribution") or "no distribution"
        kinds: dict[str, list[str]] = {}
        for component in row.get("components") or []:
            kind, _, cname = component.partition(":")
            kinds.setdefault(kind, []).append(cname)
        provided = "; ".join(f"{kind} {', '.join(names)}" if len(names) <= 3 else f"{len(names)} {_plural(kind)}"
                             for kind, names in kinds.items())
        lines.append(f"plugin {name} ({row.get('package')}, {dist} {row.get('version') or ''}".rstrip() +
                     f", source sha256 {str(row.get('source_sha256'))[:12]}): {provided}")
    return lines


def _plural(kind: str) -> str:
    return kind[:-1] + "ies" if kind.endswith("y") else kind + "s"
