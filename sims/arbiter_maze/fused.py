"""The maze simulator's fused part (:mod:`arbiter_core.fused`): the world of one compiled episode.

:func:`world_part` packs a :class:`~arbiter_maze.sim.MazeSim` into a state tuple ``W`` and
binds the world functions the fused loop and a robot's sensors call. Each does what the
simulator's method of the same job does, with the same kernels (:mod:`arbiter_maze.kernels`)
in the same order (the simulator's own ray caster's arrays, walls, their index and doors'
edges), so both give the same bits.

What the robot's sensors ask: ``world_scan(W, plan, offx, offy, max_range, out)`` (a uniform
fan from the robot-frame point (offx, offy); ``plan`` from ``offers["scan_plan"](bearings)``),
``world_cast_from(W, bearings, offsets, max_range, out)`` (one robot-frame origin per ray),
``world_markers(W, fov, max_range, offx, offy, rows) -> n`` (the visible markers as rows of
marker, bearing, distance, angular width, angular height, nearest first).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from arbiter_core.fused import FusedPart
from arbiter_core.geometry import hypot, wrap
from arbiter_core.kernels import jitable

from .kernels import advance, clear_edges, nearest_from, scan_doors, scan_walls
from .raycast import CULL_ABOVE, RayCaster

# The slots of the state tuple W.
POSE, COUNTS, ODO, PARAMS, RNG, GRID, STARTS, ENTRIES = range(8)
LINES, CLOSED, TRANSIT, CLOSING, ORDER, CLOSED_LINES = range(8, 14)
WALLS, INDEX, DOOR_EDGES, MARKERS, CULL = range(14, 19)
# COUNTS: steps, doors crossed, collided; PARAMS: dt, time limit, radius, actuation noise.
STEPS, CROSSED, COLLIDED = range(3)
DT, LIMIT, RADIUS, NOISE = range(4)
#: Slack on the time limit (as :class:`arbiter_core.simstate.SimulationState`).
TIME_SLACK = 1e-9


def world_part(sim: Any) -> FusedPart:
    """``sim``'s state and world functions; ``finish`` writes the state back into ``sim``."""
    doors, caster = sim.doors, sim._static.caster
    K = doors.n
    pts = [np.array(p, dtype=float) for p in sim._marker_pts]
    M = max((len(p) for p in pts), default=0)
    marker_pts = np.zeros((K, M, 2))
    for i, p in enumerate(pts):
        marker_pts[i, :len(p)] = p
    markers = (np.array([d.marker_center for d in sim.world.doors], dtype=float).reshape(K, 2),
               np.array([d.marker_height for d in sim.world.doors], dtype=float),
               marker_pts, np.array([len(p) for p in pts], dtype=np.int64))
    order = np.zeros(K, dtype=np.int64)
    order[:doors.crossed] = doors.order
    closed_lines = np.zeros((K, 2, 2))
    closed_lines[:doors.crossed] = doors.closed_lines()
    grid, starts, entries = sim._static.packed
    state = (np.array([sim._x, sim._y, sim._th]), np.array([sim._steps, doors.crossed, sim._collided], np.int64),
             np.array([sim._odometer]), np.array([sim.dt, sim.time_limit, sim.robot_radius, sim.actuation_noise]),
             sim._rng, (float(grid[0]), int(grid[1]), int(grid[2]), int(grid[3]), int(grid[4])), starts, entries,
             doors.lines, doors.closed, doors.transit, doors.closing, order, closed_lines,
             caster.walls.arrays, caster.index, caster.doors.arrays, markers, len(caster) > CULL_ABOVE)

    def finish() -> None:
        pose, counts = state[POSE], state[COUNTS]
        sim._x, sim._y, sim._th = (float(v) for v in pose)
        sim._steps, sim._collided, sim._odometer = int(counts[STEPS]), bool(counts[COLLIDED]), float(state[ODO][0])
        for i in order[doors.crossed:int(counts[CROSSED])].tolist():
            doors.order.append(i)
        doors.crossed = int(counts[CROSSED])
        doors.completed = bool(K) and doors.crossed == K
        sim._walls_changed()

    return FusedPart(functions=FUNCTIONS, state=state, finish=finish,
                     offers={"scan_plan": scan_plan, "n_markers": K})


def scan_plan(bearings: np.ndarray) -> tuple | None:
    """What :func:`world_scan` needs of a fan of ``bearings``; None unless they are evenly
    spaced over at most 180 degrees (the simulator's uniform scan)."""
    plan = RayCaster(np.zeros((0, 2, 2)))._plan_of(np.asarray(bearings, dtype=float))
    if plan is None:
        return None
    return (plan.inv_step, plan.off_top, plan.off_bot, plan.centre, plan.m_x, plan.m_y, plan.reverse)


@jitable
def world_step(W, v, omega):
    """:meth:`MazeSim.step` after its checks: the actuation noise, :func:`advance`, the doors it closed."""
    pose, counts, prm = W[POSE], W[COUNTS], W[PARAMS]
    if prm[NOISE] != 0.0:
        z = W[RNG].standard_normal(2)
        v *= 1.0 + prm[NOISE] * z[0]
        omega *= 1.0 + prm[NOISE] * z[1]
    n = counts[CROSSED]
    collided, x, y, th, dist, closing = advance(
        pose[0], pose[1], pose[2], v, omega, prm[DT], prm[RADIUS], W[GRID], W[STARTS], W[ENTRIES],
        W[CLOSED_LINES][:n], W[LINES], W[CLOSED], W[TRANSIT], W[CLOSING])
    counts[STEPS] += 1
    counts[COLLIDED] = collided
    if not collided:
        W[ODO][0] += dist
        pose[0], pose[1], pose[2] = x, y, th
        for q in range(closing):
            i = W[CLOSING][q]
            W[ORDER][n] = i
            for a in range(2):
                for b in range(2):
                    W[CLOSED_LINES][n, a, b] = W[LINES][i, a, b]
            n += 1
        counts[CROSSED] = n
    return collided


@jitable
def world_done(W):
    """Completed (every door crossed), or the time limit reached."""
    K = W[LINES].shape[0]
    counts, prm = W[COUNTS], W[PARAMS]
    return (K > 0 and counts[CROSSED] == K) or counts[STEPS] * prm[DT] >= prm[LIMIT] - TIME_SLACK


@jitable
def world_time(W):
    return W[COUNTS][STEPS] * W[PARAMS][DT]


@jitable
def world_pose(W):
    pose = W[POSE]
    return pose[0], pose[1], pose[2]


@jitable
def world_odometer(W):
    return W[ODO][0]


@jitable
def world_doors_crossed(W):
    return W[COUNTS][CROSSED]


@jitable
def world_doors_closed(W, out):
    closed = W[CLOSED]
    for i in range(len(closed)):
        out[i] = closed[i]


@jitable
def _origin(W, offx, offy):
    """The world-frame point at robot-frame (offx, offy) (:meth:`MazeSim._origin`)."""
    pose = W[POSE]
    x, y, th = pose[0], pose[1], pose[2]
    if offx == 0.0 and offy == 0.0:
        return x, y
    c, s = math.cos(th), math.sin(th)
    return x + c * offx - s * offy, y + s * offx + c * offy


@jitable
def world_scan(W, plan, offx, offy, R, out):
    """:meth:`MazeSim.range_scan` of a uniform fan from one robot-frame point, into ``out``."""
    inv_step, off_top, off_bot, centre, m_x, m_y, reverse = plan
    ox, oy = _origin(W, offx, offy)
    th = W[POSE][2]
    a = th + centre
    c, d, ch, sh = math.cos(a), math.sin(a), math.cos(th), math.sin(th)
    n = len(out)
    buf = np.full(2 * n, R)
    scan_walls(W[WALLS], W[INDEX], ox, oy, c, d, ch, sh, inv_step, off_top, off_bot, m_x, m_y, R, W[CULL], buf)
    scan_doors(W[DOOR_EDGES], W[CLOSED], ox, oy, c, d, ch, sh, inv_step, off_top, off_bot, m_x, m_y, R, W[CULL],
               buf)
    for k in range(n):
        r = buf[k] if buf[k] < buf[k + n] else buf[k + n]
        out[n - 1 - k if reverse else k] = r


@jitable
def world_cast_from(W, bearings, offsets, R, out):
    """:meth:`MazeSim.range_scan` with one robot-frame origin per ray (``offsets``, n x 2)."""
    pose = W[POSE]
    x, y, th = pose[0], pose[1], pose[2]
    c, s = math.cos(th), math.sin(th)
    n = len(bearings)
    ox, oy, ux, uy = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for r in range(n):
        ox[r] = x + (c * offsets[r, 0] - s * offsets[r, 1])
        oy[r] = y + (s * offsets[r, 0] + c * offsets[r, 1])
        a = bearings[r] + th
        ux[r], uy[r] = math.cos(a), math.sin(a)
    best = np.full(n, np.inf)
    nearest_from(W[WALLS], W[CLOSED], ox, oy, ux, uy, best)
    nearest_from(W[DOOR_EDGES], W[CLOSED], ox, oy, ux, uy, best)
    for r in range(n):
        out[r] = best[r] if best[r] < R else R


@jitable
def _clear(W, ox, oy, tx, ty):
    return (clear_edges(W[WALLS], W[CLOSED], ox, oy, tx - ox, ty - oy)
            and clear_edges(W[DOOR_EDGES], W[CLOSED], ox, oy, tx - ox, ty - oy))


@jitable
def world_markers(W, fov, max_range, offx, offy, rows):
    """:meth:`MazeSim.visible_markers` into ``rows`` (marker, bearing, distance, angular
    width, angular height), nearest first; how many."""
    centres, heights, pts, npts = W[MARKERS]
    closed, th = W[CLOSED], W[POSE][2]
    ox, oy = _origin(W, offx, offy)
    half = 0.5 * fov
    n = 0
    for i in range(len(closed)):
        if closed[i]:
            continue
        cx, cy = centres[i, 0], centres[i, 1]
        d = hypot(cx - ox, cy - oy)
        if d > max_range or d <= 1e-9:
            continue
        centre = math.atan2(cy - oy, cx - ox)
        bearing = wrap(centre - th)
        if abs(bearing) > half or not _clear(W, ox, oy, cx, cy):
            continue
        lo = hi = wrap(math.atan2(pts[i, 0, 1] - oy, pts[i, 0, 0] - ox) - centre)
        for q in range(1, npts[i]):
            rel = wrap(math.atan2(pts[i, q, 1] - oy, pts[i, q, 0] - ox) - centre)
            lo = rel if rel < lo else lo
            hi = rel if rel > hi else hi
        k = n
        while k > 0 and rows[k - 1, 2] > d:                  # insertion: a stable sort by distance
            rows[k] = rows[k - 1]
            k -= 1
        rows[k, 0], rows[k, 1], rows[k, 2] = i, bearing, d
        rows[k, 3], rows[k, 4] = hi - lo, 2.0 * math.atan2(0.5 * heights[i], d)
        n += 1
    return n


#: The world functions this part binds, by the fused loop's names.
FUNCTIONS = {f.__name__: f for f in (world_step, world_done, world_time, world_pose, world_odometer,
                                     world_doors_crossed, world_doors_closed, world_scan, world_cast_from,
                                     world_markers)}
