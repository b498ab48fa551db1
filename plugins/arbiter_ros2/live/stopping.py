"""Stopping a live node cleanly on SIGINT or SIGTERM.

The handlers only note the signal; the node's loops wait in short slices and call
:meth:`Stopper.check`, which raises :class:`Stopped` there, so a node always leaves through
its own clean-up (a zero command to the robot, the participant deleted).
"""
from __future__ import annotations

import signal
import time
from collections.abc import Callable
from typing import Any

#: The longest a wait blocks before the stop flag is looked at again (s).
SLICE = 0.05


class Stopped(Exception):
    """Raised where a node's loop notices a stop signal; ``signal`` names it."""

    def __init__(self, name: str):
        super().__init__(f"stopped by {name}")
        self.signal = name


class Stopper:
    """A context that turns SIGINT and SIGTERM into :class:`Stopped` at the next :meth:`check`."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.received: str | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self) -> "Stopper":
        for sig in self.SIGNALS:
            self._old[sig] = signal.signal(sig, self._note)
        return self

    def __exit__(self, *exc: Any) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)

    def _note(self, signum: int, frame: Any) -> None:
        self.received = signal.Signals(signum).name

    def check(self) -> None:
        """Raise :class:`Stopped` if a stop signal came."""
        if self.received is not None:
            raise Stopped(self.received)

    def pump_until(self, deadline: float, pump: Callable[[float], None]) -> None:
        """Call ``pump(seconds)`` until ``time.monotonic()`` reaches ``deadline``."""
        while True:
            self.check()
            left = deadline - time.monotonic()
            if left <= 0:
                return
            pump(min(SLICE, left))

    def wait_until(self, ready: Callable[[], bool], pump: Callable[[float], None], timeout: float | None) -> bool:
        """Call ``pump(slice)`` until ``ready()``; False once ``timeout`` seconds (None: never) pass."""
        end = None if timeout is None else time.monotonic() + timeout
        while not ready():
            self.check()
            left = SLICE if end is None else min(SLICE, end - time.monotonic())
            if left <= 0:
                return False
            pump(left)
        self.check()
        return True
