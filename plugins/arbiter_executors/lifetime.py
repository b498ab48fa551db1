"""Worker processes that end with the process that started them.

An executor's worker processes run :func:`die_with_parent` first (the local pool passes
it as the pool's initializer): on Linux the kernel sends them SIGKILL when their parent
ends (``prctl(PR_SET_PDEATHSIG)``); elsewhere a daemon thread watches the parent pid
and ends the worker once it changes. So a killed ``arbiter run`` leaves no idle
workers behind.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time

#: ``PR_SET_PDEATHSIG`` of ``<linux/prctl.h>``.
PR_SET_PDEATHSIG = 1
#: Seconds between two looks at the parent pid where prctl is not available.
WATCH_INTERVAL = 0.5


def set_parent_death_signal(sig: int = signal.SIGKILL) -> bool:
    """Ask the Linux kernel to send ``sig`` to this process when its parent ends; whether it could."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def watch_parent(parent: int, interval: float = WATCH_INTERVAL) -> threading.Thread:
    """A started daemon thread that ends this process (``os._exit``) once its parent is no longer ``parent``."""
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(interval)
        os._exit(1)

    thread = threading.Thread(target=watch, name="arbiter-parent-watch", daemon=True)
    thread.start()
    return thread


def die_with_parent(parent: int | None = None) -> None:
    """End this worker when its parent (pid ``parent``, default the current parent) ends.

    With prctl the signal is armed, then the parent pid checked once more (the parent
    may have ended before it was armed); without prctl a watcher thread does the job."""
    parent = os.getppid() if parent is None else parent
    if set_parent_death_signal():
        if os.getppid() != parent:
            os._exit(1)
        return
    watch_parent(parent)
