"""The ``local`` executor: a process pool over this machine's cores."""
from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from arbiter_core.errors import ArbiterInputError
from arbiter_core.executor import Executor
from arbiter_executors.lifetime import die_with_parent


class LocalExecutor(Executor):
    """A process pool on this machine (all cores by default; workers=1 runs in-process).

    Worker processes are forked where the platform allows it (cheap to start, and
    they inherit the already imported packages and registry); each builds or
    inherits its registry once and keeps it. A worker that dies (killed, out of
    memory) breaks the pool: the pool is restarted and every task without a
    result is submitted again, up to ``max_restarts`` times. Workers end with the
    process that started them (:func:`arbiter_executors.lifetime.die_with_parent`).
    """

    name = "local"

    def __init__(self, *, workers: int | None = None, address: str | None = None,
                 max_restarts: int = 3, start_method: str | None = None) -> None:
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise ArbiterInputError(f"workers: expected a positive integer, got {workers!r}")
        super().__init__(workers=workers or os.cpu_count() or 1, address=address)
        self.max_restarts = max_restarts
        methods = multiprocessing.get_all_start_methods()
        if start_method is None:
            start_method = "fork" if "fork" in methods else methods[0]
        elif start_method not in methods:
            raise ArbiterInputError(f"start_method: expected one of {', '.join(methods)}, got {start_method!r}")
        self.start_method = start_method
        self.in_process = self.workers == 1
        self._pool: ProcessPoolExecutor | None = None

    def describe(self) -> str:
        return "local (in-process)" if self.in_process else f"local ({self.workers} worker processes)"

    def _process_pool(self) -> ProcessPoolExecutor:
        """The pool, started on first use and kept for every later call (its workers keep
        their registry and compiled kernels) until :meth:`close` or until a worker dies."""
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers,
                                             mp_context=multiprocessing.get_context(self.start_method),
                                             initializer=die_with_parent, initargs=(os.getpid(),))
        return self._pool

    def _shutdown(self, wait: bool) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=wait, cancel_futures=True)
            self._pool = None

    def close(self) -> None:
        """Stop the worker processes."""
        self._shutdown(wait=True)

    def map_unordered(self, fn: Callable[[dict], Any], tasks: Sequence[dict],
                      keys: Sequence[str] | None = None) -> Iterator[Any]:
        tasks = list(tasks)
        if self.in_process:
            for task in tasks:
                yield fn(task)
            return
        pending = dict(enumerate(tasks))
        restarts = 0
        while pending:
            pool = self._process_pool()
            broken = False
            futures = {pool.submit(fn, task): i for i, task in pending.items()}
            try:
                waiting = set(futures)
                while waiting:
                    done, waiting = wait(waiting, return_when=FIRST_COMPLETED)
                    for fut in done:
                        exc = fut.exception()
                        if isinstance(exc, BrokenProcessPool):
                            broken = True
                            continue
                        if exc is not None:
                            raise exc
                        del pending[futures[fut]]
                        yield fut.result()
            finally:
                for fut in futures:
                    fut.cancel()
                if broken:
                    self._shutdown(wait=False)
            if broken and pending:
                restarts += 1
                if restarts > self.max_restarts:
                    raise RuntimeError(f"local executor: worker processes died {restarts} times; "
                                       f"{len(pending)} runs left unfinished")
