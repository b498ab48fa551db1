"""The ``dask`` executor: runs on an existing dask.distributed cluster."""
from __future__ import annotations

import hashlib
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from arbiter_core.errors import ArbiterInputError
from arbiter_core.executor import Executor

INSTALL_HINT = "pip install 'idiotypic-arbiter[dask]'"


class DaskExecutor(Executor):
    """Sends every run to an existing dask.distributed cluster (address: tcp://HOST:8786).

    The scheduler reschedules the task of a worker that dies (up to its
    ``distributed.scheduler.allowed-failures``); ``retries`` reruns a task that
    raised. Workers need this package installed; each builds its registry from
    the entry points once. dask is imported only when this executor is created.
    """

    name = "dask"

    def __init__(self, *, workers: int | None = None, address: str | None = None,
                 retries: int = 2, timeout: float = 10.0, client: Any | None = None) -> None:
        super().__init__(workers=workers, address=address)
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ArbiterInputError(f"the dask executor needs dask.distributed: {INSTALL_HINT}") from None
        self.retries = retries
        self._own_client = client is None
        if client is None:
            if not address:
                raise ArbiterInputError("the dask executor needs a scheduler address: "
                                        "--scheduler tcp://HOST:8786 or executor.address in the config")
            from distributed import Client
            try:
                client = Client(address, timeout=timeout, set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise ConnectionError(f"cannot reach the dask scheduler at {address}: {exc}") from None
        self.client = client

    def describe(self) -> str:
        try:
            n = len(self.client.scheduler_info().get("workers", {}))
        except Exception:  # noqa: BLE001 - only for the log line
            n = "?"
        return f"dask ({self.address or 'client'}, {n} workers)"

    def map_unordered(self, fn: Callable[[dict], Any], tasks: Sequence[dict],
                      keys: Sequence[str] | None = None) -> Iterator[Any]:
        from distributed import as_completed
        tasks = list(tasks)
        if not tasks:
            return
        if keys is None:
            keys = [str(i) for i in range(len(tasks))]
        # One dask key per run: a run is never computed twice at once, and a key
        # made from the run id keeps resubmissions recognisable in the dashboard.
        dkeys = [f"arbiter-run-{hashlib.sha1(k.encode()).hexdigest()[:16]}" for k in keys]
        futures = self.client.map(fn, tasks, key=dkeys, pure=False, retries=self.retries)
        try:
            for fut in as_completed(futures, loop=self.client.loop):
                yield fut.result()
        finally:
            for fut in futures:
                if not fut.done():
                    fut.cancel()
            del futures

    def close(self) -> None:
        if self._own_client and self.client is not None:
            try:
                self.client.close()
            finally:
                self.client = None
