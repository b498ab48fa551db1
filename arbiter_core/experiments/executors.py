"""The ``executor`` section of an experiment file, and making the executor it names.

:func:`check_executor` is the one check of an executor kind and its options: ``arbiter
validate`` runs it through :func:`~arbiter_core.experiments.components.check_components`
and :func:`make_executor` runs it before starting one.
"""
from __future__ import annotations

from typing import Any

from arbiter_core.errors import UnknownComponentError
from arbiter_core.executor import Executor
from arbiter_core.registry import Registry, check_params
from arbiter_core.experiments.schema import Source, integer_field, mapping_field, number_field, string_field

EXECUTOR_KEYS = ("kind", "workers", "address", "timeout")


def executor_section(src: Source, raw: Any) -> dict[str, Any]:
    """``executor``: a kind (``local`` by default) or ``{kind, workers, address, timeout}``."""
    raw = raw or {}
    if isinstance(raw, str):
        raw = {"kind": raw}
    section = mapping_field(src, raw, ("executor",), EXECUTOR_KEYS)
    executor = {"kind": string_field(src, section.get("kind", "local"), ("executor", "kind")),
                "workers": None if section.get("workers") is None
                else integer_field(src, section["workers"], ("executor", "workers"), minimum=1),
                "address": None if section.get("address") is None
                else string_field(src, section["address"], ("executor", "address"))}
    if section.get("timeout") is not None:
        executor["timeout"] = number_field(src, section["timeout"], ("executor", "timeout"), positive=True)
    return executor


def executor_options(workers: int | None = None, address: str | None = None,
                     timeout: float | None = None) -> dict[str, Any]:
    """The keyword options an executor is made with: ``workers`` and ``address`` always,
    ``timeout`` (the wait for a cluster, seconds) only when given."""
    options: dict[str, Any] = {"workers": workers, "address": address}
    if timeout is not None:
        options["timeout"] = timeout
    return options


def check_executor(registry: Registry, kind: str, options: dict[str, Any]) -> type[Executor]:
    """The registered executor class ``kind``, its ``options`` checked by its constructor's
    signature and its ``check_options``; an :class:`~arbiter_core.errors.ArbiterInputError` otherwise."""
    if kind not in registry.names("executor"):
        raise UnknownComponentError("executor", kind, registry.names("executor"), note=registry.failure_note())
    cls = registry.get("executor", kind)
    check_params(f"executor {kind!r}", cls, options)
    check = getattr(cls, "check_options", None)
    if check is not None:
        check(**options)
    return cls


def make_executor(registry: Registry, kind: str, *, workers: int | None = None,
                  address: str | None = None, timeout: float | None = None) -> Executor:
    """An executor of registered ``kind`` (``local``, ``dask``, ...), checked by :func:`check_executor`."""
    options = executor_options(workers, address, timeout)
    return check_executor(registry, kind, options)(**options)
