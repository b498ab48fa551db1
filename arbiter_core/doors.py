"""The door rule of the :class:`~arbiter_core.protocols.Simulation` protocol, kept once for every simulator.

When the robot's centre crosses an open door's line through the door, the door is *in
transit*; once the robot's disc has left the line on the far side (its centre at least its
radius from the line) the door closes, and the simulator makes its line a wall. Backing out
through the line cancels the transit. Crossing every door completes the episode.

:class:`DoorTracker` keeps which doors are open, in transit and closed; :func:`update_doors`
is the rule for one move along a path, scalar code (:func:`~arbiter_core.kernels.jitable`)
that a simulator's compiled step calls too.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .geometry import dist_point_segment
from .kernels import jitable


@jitable
def crosses_line(px, py, qx, qy, ax, ay, bx, by):
    """Whether moving from (px, py) to (qx, qy) takes a point from one side of the segment
    (ax, ay)-(bx, by) to the other through the segment. A point on the line counts as being
    on its right, so a move that ends on the line and a move that starts there are one
    crossing, not two."""
    sp = (bx - ax) * (py - ay) - (by - ay) * (px - ax) > 0.0      # p left of a->b
    sq = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax) > 0.0
    if sp == sq:
        return False
    d1x, d1y = qx - px, qy - py
    d2x, d2y = bx - ax, by - ay
    den = d1x * d2y - d1y * d2x
    if den == 0.0:
        return False
    u = ((ax - px) * d1y - (ay - py) * d1x) / den                 # position along a-b
    return 0.0 <= u <= 1.0


@jitable
def update_doors(path, m, lines, closed, transit, radius, closing):
    """The door rule for a move along the first ``m`` points of ``path`` (m x 2, the robot
    centre's positions in order): toggles ``transit`` of each open door whose line a step
    crosses, closes (``closed``) each door in transit that the disc at the path's end has
    left, writes those doors' indices into ``closing`` in order and returns how many.
    Doors farther from the path's end than the move's length (plus 0.5 m) are skipped
    unless in transit: no step of the move can reach them."""
    x, y = path[m - 1, 0], path[m - 1, 1]
    ddx, ddy = x - path[0, 0], y - path[0, 1]
    reach = 0.5 + math.sqrt(ddx * ddx + ddy * ddy)
    count = 0
    for i in range(lines.shape[0]):
        if closed[i]:
            continue
        ax, ay, bx, by = lines[i, 0, 0], lines[i, 0, 1], lines[i, 1, 0], lines[i, 1, 1]
        if not transit[i] and (min(ax, bx) - reach > x or x > max(ax, bx) + reach
                               or min(ay, by) - reach > y or y > max(ay, by) + reach):
            continue
        for k in range(m - 1):
            if crosses_line(path[k, 0], path[k, 1], path[k + 1, 0], path[k + 1, 1], ax, ay, bx, by):
                transit[i] = not transit[i]
        if transit[i] and dist_point_segment(x, y, ax, ay, bx, by) >= radius:
            transit[i] = False
            closed[i] = True
            closing[count] = i
            count += 1
    return count


class DoorTracker:
    """Which of a world's doors are open, in transit or closed (the module docstring's rule).

    ``lines`` are the doors' crossing lines (K x 2 x 2). A simulator calls :meth:`move`
    after every move that was not refused (or runs :func:`update_doors` on
    :attr:`closed`, :attr:`transit` and :attr:`closing` in a compiled step and then calls
    :meth:`closed_by`); it makes the returned doors' lines walls.
    """

    def __init__(self, lines: Sequence | np.ndarray):
        self.lines = np.ascontiguousarray(np.asarray(lines, dtype=float).reshape(-1, 2, 2))
        self.n = len(self.lines)
        self.reset()

    def reset(self) -> None:
        """Every door open."""
        self.closed = np.zeros(self.n, dtype=np.bool_)
        self.transit = np.zeros(self.n, dtype=np.bool_)
        self.closing = np.zeros(self.n, dtype=np.int64)
        self.order: list[int] = []
        self.crossed = 0
        self.completed = False

    def move(self, path: np.ndarray, radius: float) -> list[int]:
        """The door rule for a move along ``path`` (m x 2); the doors it closed, in order."""
        if not self.n:
            return []
        return self.closed_by(update_doors(path, len(path), self.lines, self.closed, self.transit,
                                           float(radius), self.closing))

    def closed_by(self, count: int) -> list[int]:
        """Count the ``count`` doors that :func:`update_doors` just closed; their indices, in order."""
        done = self.closing[:count].tolist()
        for i in done:
            self._count(i)
        return done

    def close(self, i: int) -> None:
        """Close door ``i`` (crossed)."""
        self.transit[i] = False
        self.closed[i] = True
        self._count(i)

    def _count(self, i: int) -> None:
        self.order.append(i)
        self.crossed += 1
        self.completed = self.crossed == self.n

    def place(self, closed: Sequence[bool]) -> None:
        """Exactly the doors ``closed`` closed, none in transit (for reading sensors at a traced state)."""
        self.reset()
        for i, c in enumerate(closed):
            if c:
                self.closed[i] = True
                self._count(i)

    @property
    def doors_closed(self) -> tuple[bool, ...]:
        return tuple(bool(c) for c in self.closed)

    def closed_lines(self) -> np.ndarray:
        """The closed doors' lines in the order they closed (k x 2 x 2)."""
        return self.lines[self.order] if self.order else np.zeros((0, 2, 2))
