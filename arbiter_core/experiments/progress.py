"""Progress of an experiment's runs on stderr: a tqdm bar on a terminal, plain lines elsewhere.

Logs, CI and ``nohup`` get a line such as ``runs: 12/60 done, 1.9 runs/s, about 25 s
left`` at most every ``interval`` seconds (when a run finishes), plus the first and the
last line, so a long experiment is never silent for long and the log stays short. The
rate is measured from the first run this session finished: the time before it (starting
the workers, compiling the kernels) is start-up, not the pace of the runs.
"""
from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any, TextIO


class LineProgress:
    """Plain progress lines: runs done / total, the rate of this session and the time left."""

    def __init__(self, total: int, initial: int = 0, *, interval: float = 5.0, stream: TextIO | None = None,
                 clock: Callable[[], float] = time.monotonic):
        self.total, self.n, self.initial = total, initial, initial
        self.interval = interval
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self.started = self.last = clock()
        self.first: tuple[float, int] | None = None   # (time, runs done) when the first run finished
        self._print()

    def line(self) -> str:
        text = f"runs: {self.n}/{self.total} done"
        if self.first is not None:
            new, elapsed = self.n - self.first[1], self.clock() - self.first[0]
            if new > 0 and elapsed > 0:
                rate = new / elapsed
                left = max(self.total - self.n, 0) / rate
                text += f", {rate:.3g} runs/s, about {_duration(left)} left"
        return text

    def _print(self) -> None:
        print(self.line(), file=self.stream, flush=True)
        self.last, self.printed = self.clock(), self.n

    def update(self, k: int = 1) -> None:
        self.n += k
        if self.first is None:
            self.first = (self.clock(), self.n)
        if self.clock() - self.last >= self.interval:
            self._print()

    def close(self, finished: bool = True) -> None:
        if finished and self.n < self.total:  # a chosen system already in its stage runs once
            self.total = self.n
        if self.n != self.printed:
            self._print()


class BarProgress:
    """The tqdm bar, for a terminal."""

    def __init__(self, total: int, initial: int = 0, stream: TextIO | None = None):
        from tqdm import tqdm
        tqdm.monitor_interval = 0  # no monitor thread: worker processes are forked
        self.bar = tqdm(total=total, initial=initial, unit="run", desc="runs",
                        file=stream if stream is not None else sys.stderr, dynamic_ncols=True)

    def update(self, k: int = 1) -> None:
        self.bar.update(k)

    def close(self, finished: bool = True) -> None:
        if finished and self.bar.n < self.bar.total:  # a chosen system was already in its stage
            self.bar.total = self.bar.n
            self.bar.refresh()
        self.bar.close()


class NoProgress:
    """Nothing shown."""

    def update(self, k: int = 1) -> None:
        pass

    def close(self, finished: bool = True) -> None:
        pass


def make_progress(total: int, initial: int, enabled: bool | None, *, interval: float = 5.0,
                  stream: TextIO | None = None) -> Any:
    """``enabled`` True: a bar; False: nothing; None: a bar on a terminal, else plain lines
    every ``interval`` seconds (``interval`` 0: a line per run; negative: nothing)."""
    stream = stream if stream is not None else sys.stderr
    if enabled is False:
        return NoProgress()
    if enabled or _isatty(stream):
        return BarProgress(total, initial, stream)
    if interval < 0:
        return NoProgress()
    return LineProgress(total, initial, interval=interval, stream=stream)


def _isatty(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    if seconds < 90:
        return f"{seconds} s"
    if seconds < 5400:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"
