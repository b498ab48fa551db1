"""The state every :class:`~arbiter_core.protocols.Simulation` reports, kept once for all simulators.

:class:`SimulationState` holds the step count, the odometer, the collision flag and the doors
(a :class:`~arbiter_core.doors.DoorTracker`) and answers the protocol's state properties from
them: ``time``, ``pose``, ``odometer``, ``collided``, ``doors_crossed``, ``n_doors``,
``doors_closed`` (:class:`~arbiter_core.protocols.DoorStates`), ``completed`` and ``done``.
A simulator inherits it, sets ``dt``, ``time_limit`` and ``doors``, calls :meth:`reset_state`
when it resets and :meth:`count_step` after every step, and keeps the pose in ``_x``, ``_y``,
``_th`` (or overrides :attr:`pose`); :func:`check_command` checks what a step is commanded.
"""
from __future__ import annotations

import math

from .doors import DoorTracker
from .errors import ArbiterInputError

#: Slack on the time limit, so that a limit that is a multiple of dt ends on that step.
TIME_SLACK = 1e-9


def check_command(v: float, omega: float) -> tuple[float, float]:
    """A step's command (v m/s, omega rad/s) as finite floats, or an input error."""
    v, omega = float(v), float(omega)
    if not (math.isfinite(v) and math.isfinite(omega)):
        raise ArbiterInputError(f"step: expected finite (v, omega), got ({v!r}, {omega!r})")
    return v, omega


class SimulationState:
    """The state properties of the Simulation protocol (module docstring)."""

    dt: float
    time_limit: float
    doors: DoorTracker
    _x: float
    _y: float
    _th: float

    def reset_state(self) -> None:
        """Time 0, odometer 0, no collision, every door open."""
        self._steps = 0
        self._odometer = 0.0
        self._collided = False
        self.doors.reset()

    def count_step(self, collided: bool, distance: float) -> None:
        """One step of ``dt`` taken: ``distance`` travelled unless it was refused (``collided``)."""
        self._steps += 1
        self._collided = collided
        if not collided:
            self._odometer += distance

    @property
    def time(self) -> float:
        return self._steps * self.dt

    @property
    def pose(self) -> tuple[float, float, float]:
        return (self._x, self._y, self._th)

    @property
    def odometer(self) -> float:
        return self._odometer

    @property
    def collided(self) -> bool:
        return self._collided

    @property
    def doors_crossed(self) -> int:
        return self.doors.crossed

    @property
    def n_doors(self) -> int:
        return self.doors.n

    @property
    def doors_closed(self) -> tuple[bool, ...]:
        return self.doors.doors_closed

    @property
    def completed(self) -> bool:
        return self.doors.completed

    @property
    def done(self) -> bool:
        """Completed, or the time limit reached."""
        return self.doors.completed or self._steps * self.dt >= self.time_limit - TIME_SLACK
