"""What an episode tells: who runs it, each iteration as it happened (:class:`IterationRecord`,
kept in :mod:`arbiter_core.trace`), and its result.

These are the values the observer hooks receive (:mod:`arbiter_core.hookspecs`) and what
an experiment writes for each run; :mod:`arbiter_core.episode` makes them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .trace import IterationRecord

__all__ = ["EpisodeInfo", "EpisodeResult", "IterationRecord"]


@dataclass(frozen=True)
class EpisodeInfo:
    """What an observer hook is told about the episode it is watching."""

    world: str
    arbiter: str
    robot: str
    seed: int
    run_id: str | None = None
    antibodies: tuple[str, ...] = ()
    antigens: tuple[str, ...] = ()


@dataclass
class EpisodeResult:
    """The outcome of one episode.

    ``T`` is the task time (the time the last door was crossed, or the time
    limit), ``stalls`` is sigma (the number of stall episodes), ``mu_count`` the
    number of iterations with chosen != alpha. The trace holds one
    :class:`IterationRecord` per iteration when recorded. ``arbiter_statistics``
    holds the arbiter's own per-episode figures (:meth:`Arbiter.statistics`).
    """

    world: str
    arbiter: str
    seed: int
    T: float
    stalls: int
    completed: bool
    iterations: int
    mu_count: int
    stall_iterations: int
    stall_differences: int
    collisions: int
    doors_crossed: int
    antibody_usage: list[int]
    final_paratope: np.ndarray
    initial_paratope: np.ndarray | None = None
    trace: list[IterationRecord] = field(default_factory=list)
    arbiter_statistics: dict[str, float | None] = field(default_factory=dict)
    #: The end state: the pose when the episode ended and, where the world tells, its closed doors.
    final_pose: tuple[float, float, float] | None = None
    final_doors_closed: tuple[bool, ...] | None = None

    @property
    def mu_rate(self) -> float:
        """Share of iterations with chosen != alpha."""
        return self.mu_count / self.iterations if self.iterations else 0.0

    @property
    def difference_rate_stall(self) -> float | None:
        """Share of stall iterations with chosen != alpha (None without any)."""
        return self.stall_differences / self.stall_iterations if self.stall_iterations else None

    @property
    def difference_rate_free(self) -> float | None:
        """Share of iterations without a stall antigen with chosen != alpha."""
        free = self.iterations - self.stall_iterations
        return (self.mu_count - self.stall_differences) / free if free else None
