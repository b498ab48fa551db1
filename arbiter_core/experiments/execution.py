"""How an experiment's runs are executed: the ``executor`` section of a file and the
:class:`ExecutorSettings` that make the executor.

Three things carry the word: the abstract :class:`~arbiter_core.executor.Executor` (the
core interface an executor implements), the ``arbiter_executors`` plugin (the built-in
``local`` and ``dask`` executors) and, here, the *settings* an experiment runs with: which
registered executor, with how many workers, where its cluster is and how long to wait
for it. :meth:`ExecutorSettings.check` is the one check of a kind and its options
(``arbiter validate`` runs it through
:func:`~arbiter_core.experiments.components.check_components`), :meth:`ExecutorSettings.make`
starts one.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from arbiter_core.errors import UnknownComponentError
from arbiter_core.executor import Executor
from arbiter_core.registry import Registry, check_params
from arbiter_core.experiments.schema import Source, integer_field, mapping_field, number_field, string_field

EXECUTOR_KEYS = ("kind", "workers", "address", "timeout")


@dataclass(frozen=True)
class ExecutorSettings:
    """Which executor runs an experiment and its options: ``kind`` (a registered executor,
    ``local`` by default), ``workers`` (tasks at once; None for the executor's default),
    ``address`` (its cluster's, for those that connect to one) and ``timeout`` (seconds to
    wait for that cluster; None for the executor's default)."""

    kind: str = "local"
    workers: int | None = None
    address: str | None = None
    timeout: float | None = None

    @classmethod
    def of(cls, section: dict[str, Any]) -> "ExecutorSettings":
        """The settings of a normalized ``executor`` section (:func:`executor_section`)."""
        return cls(section.get("kind", "local"), section.get("workers"), section.get("address"),
                   section.get("timeout"))

    def override(self, *, kind: str | None = None, workers: int | None = None, address: str | None = None,
                 timeout: float | None = None) -> "ExecutorSettings":
        """These settings with every option given (not None) in its place; an ``address``
        without a ``kind`` means the ``dask`` executor (``arbiter run --scheduler``)."""
        if kind is None and address is not None:
            kind = "dask"
        given = {"kind": kind, "workers": workers, "address": address, "timeout": timeout}
        return replace(self, **{k: v for k, v in given.items() if v is not None})

    def options(self) -> dict[str, Any]:
        """The keyword options the executor is made with: ``workers`` and ``address`` always,
        ``timeout`` only when set."""
        options: dict[str, Any] = {"workers": self.workers, "address": self.address}
        if self.timeout is not None:
            options["timeout"] = self.timeout
        return options

    def check(self, registry: Registry) -> type[Executor]:
        """The registered executor class of ``kind``, its options checked by its constructor's
        signature and its ``check_options``; an :class:`~arbiter_core.errors.ArbiterInputError` otherwise."""
        if self.kind not in registry.names("executor"):
            raise UnknownComponentError("executor", self.kind, registry.names("executor"),
                                        note=registry.failure_note())
        cls = registry.get("executor", self.kind)
        options = self.options()
        check_params(f"executor {self.kind!r}", cls, options)
        check = getattr(cls, "check_options", None)
        if check is not None:
            check(**options)
        return cls

    def make(self, registry: Registry) -> Executor:
        """A started executor of these settings, checked by :meth:`check`."""
        return self.check(registry)(**self.options())


def executor_section(src: Source, raw: Any) -> dict[str, Any]:
    """``executor``: a kind (``local`` by default) or ``{kind, workers, address, timeout}``,
    normalized as ``experiment.json`` records it (``timeout`` only when given)."""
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


def make_executor(registry: Registry, kind: str, *, workers: int | None = None,
                  address: str | None = None, timeout: float | None = None) -> Executor:
    """An executor of registered ``kind`` (``local``, ``dask``, ...): ``ExecutorSettings(...).make``."""
    return ExecutorSettings(kind, workers, address, timeout).make(registry)
