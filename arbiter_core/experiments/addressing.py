"""Dotted paths that address one value of an experiment file, and ``--set`` overrides.

A path is the keys from the top of the YAML mapping down to the value, joined by
dots; a list element is addressed by its index, written as a number::

    systems.I_D.params.b          stages.0.runs.D1          stages.1.world_options.dt

Both sweep axes (:mod:`arbiter_core.experiments.sweep`) and ``arbiter run|validate --set
PATH=VALUE`` use them. Setting a value works on the raw mapping, before
validation; a key that is absent is created (with any missing mappings on the way),
so a parameter the file leaves at its default can be set, while a misspelt key of
the fixed schema is reported by the validation that follows (``unknown key``).
"""
from __future__ import annotations

import copy
import re
from collections.abc import Iterable
from typing import Any

import yaml

from arbiter_core.experiments.schema import YamlLoader, kind_of
from arbiter_core.errors import ArbiterInputError

_PART = re.compile(r"^[^.\s]+$")


def parse_path(text: str) -> tuple[str, ...]:
    """``"stages.0.runs"`` -> ``("stages", "0", "runs")``; empty parts are an error."""
    if not isinstance(text, str) or not text:
        raise ArbiterInputError(f"expected a dotted path such as systems.I_D.params.b, got {text!r}")
    parts = tuple(text.split("."))
    if not all(_PART.match(p) for p in parts):
        raise ArbiterInputError(f"{text!r}: expected a dotted path such as systems.I_D.params.b "
                                f"(keys joined by '.', list indices as numbers)")
    return parts


def _mapping_key(node: dict, parts: tuple[str, ...], i: int) -> tuple[Any, int]:
    """The key of ``node`` that ``parts[i:]`` starts with, and the index after it.

    The longest run of parts that joined by dots is an existing key wins, so a
    label containing dots (``I_D.v2``) is addressable; otherwise the single part
    (an existing integer key if the part is one, else the string)."""
    for j in range(len(parts), i, -1):
        key = ".".join(parts[i:j])
        if key in node:
            return key, j
    part = parts[i]
    if part.isdigit() and int(part) in node:
        return int(part), i + 1
    return part, i + 1


def set_value(data: Any, path: tuple[str, ...], value: Any) -> None:
    """Set the value at ``path`` in the raw configuration ``data`` (in place).

    Missing keys and mappings on the way are created; a system given in short form
    (``R8: R8``) is expanded to ``{arbiter: R8}`` when a path goes into it. Raises
    :class:`ArbiterInputError` naming the part of the path that cannot be followed.
    """
    node, i, trail = data, 0, []
    while True:
        where = ".".join(trail) or "the top level"
        if isinstance(node, list):
            part = path[i]
            if not part.isdigit():
                raise ArbiterInputError(f"{where} is a list: expected an index (a number), got {part!r}")
            key: Any = int(part)
            if key >= len(node):
                raise ArbiterInputError(f"{where}[{key}]: index out of range, {where} has {len(node)} "
                                        f"item{'s' if len(node) != 1 else ''} (indices from 0)")
            nxt = i + 1
        elif isinstance(node, dict):
            key, nxt = _mapping_key(node, path, i)
        else:
            raise ArbiterInputError(f"{where} is {kind_of(node)}, not a mapping or a list: "
                                    f"cannot go into it for {'.'.join(path[i:])!r}")
        if nxt == len(path):
            node[key] = value
            return
        child = node[key] if isinstance(node, list) else node.get(key)
        if child is None:
            child = node[key] = {}
        elif isinstance(child, str) and trail == ["systems"]:
            child = node[key] = {"arbiter": child}
        node, i = child, nxt
        trail.append(str(key))


def parse_override(text: str) -> tuple[str, tuple[str, ...], Any]:
    """``"time_limit=200"`` -> ``("time_limit", ("time_limit",), 200)``: the path, its
    parts and the value parsed as YAML (``[10, 80]``, ``{D1: 1}``, ``.inf``, ``null``) by the
    loader of the experiment files, so ``1e9`` is the number it is in a file."""
    if "=" not in text:
        raise ArbiterInputError(f"--set {text}: expected PATH=VALUE, e.g. --set time_limit=200")
    path_text, value_text = text.split("=", 1)
    path_text = path_text.strip()
    try:
        parts = parse_path(path_text)
    except ArbiterInputError as exc:
        raise ArbiterInputError(f"--set {text}: {exc}") from None
    try:
        value = yaml.load(value_text, Loader=YamlLoader) if value_text.strip() else None
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ArbiterInputError(f"--set {text}: the value is not valid YAML: {problem}") from None
    return path_text, parts, value


def apply_overrides(data: Any, overrides: Iterable[str]) -> Any:
    """A deep copy of the raw configuration ``data`` with every ``PATH=VALUE`` set in turn."""
    out = copy.deepcopy(data)
    if not isinstance(out, dict):
        raise ArbiterInputError(f"--set: the configuration is {kind_of(out)}, not a mapping")
    for text in overrides:
        _, parts, value = parse_override(text)
        try:
            set_value(out, parts, value)
        except ArbiterInputError as exc:
            raise ArbiterInputError(f"--set {text}: {exc}") from None
    return out
