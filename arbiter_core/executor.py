"""How an experiment's runs are executed: the abstract :class:`Executor`.

An executor maps a function over run tasks and yields the results as they
finish, in any order. A task is a plain ``dict`` (picklable, small: names,
numbers and the initial paratope as nested lists) and the function is a
module-level function (:func:`arbiter_core.experiments.experiment.execute_task`), so a worker
process needs nothing from the driver but the installed packages: it builds its
own registry from the entry points once and keeps it for every later task.

Executors are components like any other: a plugin registers a subclass with
``register.add_executor(cls)`` and an experiment names it (``executor: {kind: NAME}``
or ``arbiter run --executor NAME``). The built-in ones, ``local`` (a process pool)
and ``dask`` (an existing dask.distributed cluster), live in the
``arbiter_executors`` plugin.

Contract: every task given to :meth:`Executor.map_unordered` yields exactly one
result, or the iteration raises. An executor may retry a task whose worker died
(so the function may run twice for one task), which is why the driver writes
each result once, keyed by the task's ``run_id``.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from typing import Any, ClassVar


class Executor(ABC):
    """Runs tasks, somewhere, and yields their results as they finish.

    Constructors take keyword parameters only: ``workers`` (how many tasks run at
    once; ``None`` for the executor's default) and ``address`` (where the
    executor's cluster is, for those that connect to one). An executor that does
    not use one of them ignores it.
    """

    name: ClassVar[str] = ""
    #: True when tasks run in the calling process (so a function holding
    #: unpicklable state, such as an explicit registry, may be used).
    in_process: bool = False

    def __init__(self, *, workers: int | None = None, address: str | None = None) -> None:
        self.workers = workers
        self.address = address

    @classmethod
    def check_options(cls, **options: Any) -> None:
        """Check the ``executor`` options of a config (``workers``, ``address``,
        ``timeout``) without starting anything; raise ArbiterInputError on a bad one.
        ``arbiter validate`` calls it; the default accepts everything."""

    @abstractmethod
    def map_unordered(self, fn: Callable[[dict], Any], tasks: Sequence[dict],
                      keys: Sequence[str] | None = None) -> Iterator[Any]:
        """Call ``fn(task)`` for every task and yield each result as it finishes.

        ``keys`` (one per task, unique, e.g. the run ids) name the tasks for
        executors that track them. An exception raised by ``fn`` propagates out
        of the iteration (remaining tasks are cancelled); a worker that dies is
        the executor's to handle, by rerunning its task elsewhere.
        """

    def close(self) -> None:
        """Release workers and connections. Called once, when the experiment ends."""

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def describe(self) -> str:
        """One line for logs, e.g. ``local (2 workers)``."""
        return self.name
