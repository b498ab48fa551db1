"""The ``dask`` executor: runs on an existing dask.distributed cluster."""
from __future__ import annotations

import asyncio
import hashlib
import re
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from arbiter_core.errors import ArbiterInputError
from arbiter_core.executor import Executor
from arbiter_core.validation import check_number

INSTALL_HINT = "pip install 'idiotypic-arbiter[dask]'"
DEFAULT_TIMEOUT = 10.0
_ADDRESS_RE = re.compile(r"^(?:(?:tcp|tls|ws|wss|ucx)://)?(?:\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$"
                         r"|^inproc://\S+$")


def check_address(address: Any) -> str:
    """``address`` if it has the form of a scheduler address (``tcp://HOST:PORT``,
    ``tls://...``, ``HOST:PORT``), else :class:`ArbiterInputError`."""
    m = _ADDRESS_RE.match(address) if isinstance(address, str) else None
    if m is None or (m.group(1) is not None and not 0 < int(m.group(1)) < 65536):
        raise ArbiterInputError(f"scheduler address: expected a dask scheduler address like tcp://HOST:8786, "
                                f"got {address!r}")
    return address


def check_timeout(timeout: Any) -> float:
    """``timeout`` (seconds to wait for the scheduler) as a float > 0, else :class:`ArbiterInputError`."""
    return check_number("timeout", timeout, low=0.0, strict_low=True)


def probe_scheduler(address: str, timeout: float) -> None:
    """Ask ``address`` for its identity and raise ``ConnectionError`` unless a dask
    scheduler answers within ``timeout`` seconds. It runs on its own event loop in a
    daemon thread, so a server that accepts and never answers cannot hold us."""
    outcome: list[BaseException | dict] = []

    async def ask() -> dict:
        from distributed.comm import connect
        from distributed.security import Security
        # the client's TLS settings from the dask config, as Client itself would use
        comm = await connect(address, timeout=timeout, **Security().get_connection_args("client"))
        try:
            await comm.write({"op": "identity"})
            return await comm.read()
        finally:
            comm.abort()

    def target() -> None:
        try:
            outcome.append(asyncio.run(asyncio.wait_for(ask(), timeout)))
        except BaseException as exc:  # noqa: BLE001 - reported below, in the caller's thread
            outcome.append(exc)

    thread = threading.Thread(target=target, name="arbiter-dask-probe", daemon=True)
    thread.start()
    thread.join(timeout + 1.0)
    if not outcome or isinstance(outcome[0], (TimeoutError, asyncio.TimeoutError)):
        raise ConnectionError(f"no dask scheduler answered at {address} within {timeout:g} s "
                              f"(is the address right? a scheduler listens on 8786 by default, its dashboard "
                              f"on 8787; --connect-timeout or executor.timeout sets the wait)")
    answer = outcome[0]
    if isinstance(answer, OSError):
        raise ConnectionError(f"cannot reach the dask scheduler at {address}: {answer}")
    if not isinstance(answer, dict) or answer.get("type") != "Scheduler":
        raise ConnectionError(f"{address} answered, but not as a dask scheduler (is it the dashboard port? "
                              f"a scheduler listens on 8786 by default)")


class DaskExecutor(Executor):
    """Sends every run to an existing dask.distributed cluster (address: tcp://HOST:8786).

    The scheduler reschedules the task of a worker that dies (up to its
    ``distributed.scheduler.allowed-failures``); ``retries`` reruns a task that
    raised. ``timeout`` bounds the wait for the scheduler (seconds, default 10).
    Workers need this package installed; each builds its registry from the entry
    points once. dask is imported only when this executor is created.
    """

    name = "dask"

    @classmethod
    def check_options(cls, *, workers: int | None = None, address: str | None = None,
                      timeout: float | None = None) -> None:
        """The address form and the timeout, checked without connecting."""
        if address is not None:
            check_address(address)
        if timeout is not None:
            check_timeout(timeout)

    def __init__(self, *, workers: int | None = None, address: str | None = None,
                 retries: int = 2, timeout: float | None = None, client: Any | None = None) -> None:
        super().__init__(workers=workers, address=address)
        self.check_options(address=address, timeout=timeout)
        timeout = DEFAULT_TIMEOUT if timeout is None else float(timeout)
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ArbiterInputError(f"the dask executor needs dask.distributed: {INSTALL_HINT}") from None
        self.retries = retries
        self.timeout = timeout
        self._own_client = client is None
        if client is None:
            if not address:
                raise ArbiterInputError("the dask executor needs a scheduler address: "
                                        "--scheduler tcp://HOST:8786 or executor.address in the config")
            probe_scheduler(address, timeout)
            client = _connect(address, timeout)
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


def _connect(address: str, timeout: float) -> Any:
    """A ``Client`` on ``address`` (after :func:`probe_scheduler` has had an answer);
    a failure to start is a ``ConnectionError`` naming the address."""
    from distributed import Client
    try:
        return Client(address, timeout=timeout, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - any failure to start is "cannot reach"
        raise ConnectionError(f"cannot reach the dask scheduler at {address}: {type(exc).__name__}: {exc}") from None
