"""The maze simulator's fused part (:mod:`arbiter_core.fused`): the world of one compiled episode.

:func:`world_part` packs a :class:`~arbiter_maze.sim.MazeSim` into a state ``W`` = (float
heap, int heap, bool heap, generator) (:class:`arbiter_core.fused.Heaps`) and binds the world
functions the fused loop and a robot's sensors call. Each does what the simulator's method of
the same job does, with the same kernels (:mod:`arbiter_maze.kernels`) on the same arrays (the
simulator's ray caster: walls, their index, doors' edges), in the same order, so both give the
same bits.

What the robot's sensors ask: ``world_scan(W, plan, offx, offy, max_range, out)`` (a uniform
fan from the robot-frame point (offx, offy); ``plan`` from ``offers["scan_plan"](bearings)``),
``world_cast(W, bearings, offx, offy, max_range, out)`` (any fan from one robot-frame point, cast
densely: what the simulator does for a fan that is not uniform over at most 180 degrees, such
as a 360 degree laser), ``world_cast_from(W, bearings, offsets, max_range, out)`` (one
robot-frame origin per ray),
``world_markers(W, fov, max_range, offx, offy, rows) -> n`` (the visible markers as rows of
marker, bearing, distance, angular width, angular height, nearest first).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from arbiter_core.fused import FusedPart, Heaps, bview, fview, iview
from arbiter_core.geometry import hypot, wrap
from arbiter_core.kernels import jitable

from .kernels import advance, cast, clear_edges, nearest_from, scan_doors, scan_walls
from .raycast import CULL_ABOVE, RayCaster

# The float heap's scalars.
X, Y, TH, ODO, DT, LIMIT, RADIUS, NOISE, GRID_INV = range(9)
N_FLOATS = 9
# The int heap's scalars, then the offsets (into their heap) and sizes of the arrays.
STEPS, CROSSED, COLLIDED, GRID_I0, GRID_J0, GRID_NI, GRID_NJ, K, CULL, M = range(10)
ENTRIES, N_ENTRIES, STARTS, N_STARTS, LINES, CLOSED_LINES, CLOSED, TRANSIT, CLOSING, ORDER = range(10, 20)
WALLS_F, WALLS_I, WALLS_E, WALLS_NV, DOORS_F, DOORS_I, DOORS_E, DOORS_NV = range(20, 28)
INDEX_F, INDEX_I, INDEX_ORDER, INDEX_ROWS, INDEX_CELLS, INDEX_COLS, MARKERS_F, MARKERS_N = range(28, 36)
N_INTS = 36
#: Slack on the time limit (as :class:`arbiter_core.simstate.SimulationState`).
TIME_SLACK = 1e-9


def world_part(sim: Any) -> FusedPart:
    """``sim``'s state and world functions; ``finish`` writes the state back into ``sim``."""
    doors, caster = sim.doors, sim._static.caster
    h = Heaps(N_FLOATS, N_INTS)
    grid, starts, entries = sim._static.packed
    h.put(ENTRIES, entries, np.float64)
    h.put(STARTS, starts, np.int64)
    h.put(LINES, doors.lines, np.float64)
    closed_lines = np.zeros((doors.n, 2, 2))
    closed_lines[:doors.crossed] = doors.closed_lines()
    order = np.zeros(doors.n, dtype=np.int64)
    order[:doors.crossed] = doors.order
    h.put(CLOSED_LINES, closed_lines, np.float64)
    for slot, a in ((CLOSED, doors.closed), (TRANSIT, doors.transit)):
        h.put(slot, a, np.bool_)
    h.put(CLOSING, doors.closing, np.int64)
    h.put(ORDER, order, np.int64)
    for (f_slot, i_slot), edges in (((WALLS_F, WALLS_I), caster.walls), ((DOORS_F, DOORS_I), caster.doors)):
        h.put(f_slot, edges.arrays[0], np.float64)
        h.put(i_slot, edges.arrays[1], np.int64)
    gf, gi, index_order, rows = caster.index
    h.put(INDEX_F, gf, np.float64)
    h.put(INDEX_I, gi, np.int64)
    h.put(INDEX_ORDER, index_order, np.int64)
    h.put(INDEX_ROWS, rows, np.float64)
    pts, counts = _markers(sim)
    h.put(MARKERS_F, pts, np.float64)
    h.put(MARKERS_N, counts, np.int64)
    f, i, b, _ = h.build()
    f[[X, Y, TH, ODO, DT, LIMIT, RADIUS, NOISE, GRID_INV]] = (sim._x, sim._y, sim._th, sim._odometer, sim.dt,
                                                               sim.time_limit, sim.robot_radius, sim.actuation_noise,
                                                               grid[0])
    i[[STEPS, CROSSED, COLLIDED, GRID_I0, GRID_J0, GRID_NI, GRID_NJ, K, CULL, M]] = (
        sim._steps, doors.crossed, sim._collided, grid[1], grid[2], grid[3], grid[4], doors.n,
        len(caster) > CULL_ABOVE, (pts.shape[1] - 3) // 2)
    i[[N_ENTRIES, N_STARTS, WALLS_E, WALLS_NV, DOORS_E, DOORS_NV, INDEX_CELLS, INDEX_COLS]] = (
        len(entries), len(starts), len(caster.walls), caster.walls.arrays[2], len(caster.doors), caster.doors.arrays[2],
        index_order.shape[0], index_order.shape[1])
    state = (f, i, b, sim._rng)

    def finish() -> None:
        sim._x, sim._y, sim._th = float(f[X]), float(f[Y]), float(f[TH])
        sim._steps, sim._collided, sim._odometer = int(i[STEPS]), bool(i[COLLIDED]), float(f[ODO])
        K_ = doors.n
        doors.closed[:] = b[i[CLOSED]:i[CLOSED] + K_]
        doors.transit[:] = b[i[TRANSIT]:i[TRANSIT] + K_]
        doors.closing[:] = i[i[CLOSING]:i[CLOSING] + K_]
        for q in i[i[ORDER] + doors.crossed:i[ORDER] + int(i[CROSSED])].tolist():
            doors.order.append(q)
        doors.crossed = int(i[CROSSED])
        doors.completed = bool(K_) and doors.crossed == K_
        sim._walls_changed()

    return FusedPart(functions=FUNCTIONS, state=state, finish=finish,
                     offers={"scan_plan": scan_plan, "n_markers": doors.n})


def _markers(sim: Any) -> tuple[np.ndarray, np.ndarray]:
    """Per door: marker centre x, y, height, then its polygon's points (padded); the point counts."""
    pts = [np.array(p, dtype=float).reshape(-1, 2) for p in sim._marker_pts]
    M = max((len(p) for p in pts), default=0)
    out = np.zeros((len(pts), 3 + 2 * M))
    for k, (door, p) in enumerate(zip(sim.world.doors, pts)):
        out[k, :3] = (door.marker_center[0], door.marker_center[1], door.marker_height)
        out[k, 3:3 + 2 * len(p)] = p.ravel()
    return out, np.array([len(p) for p in pts], dtype=np.int64)


def scan_plan(bearings: np.ndarray) -> tuple | None:
    """What :func:`world_scan` needs of a fan of ``bearings``: ((1 / step, the interval's top and
    bottom offsets, the fan's centre), minus the ray directions per slot (2 x 2n), reversed);
    None unless they are evenly spaced over at most 180 degrees (the simulator's uniform scan)."""
    plan = RayCaster(np.zeros((0, 2, 2)))._plan_of(np.asarray(bearings, dtype=float))
    if plan is None:
        return None
    return (np.array([plan.inv_step, plan.off_top, plan.off_bot, plan.centre]), np.stack([plan.m_x, plan.m_y]),
            plan.reverse)


@jitable
def _walls(W):
    i = W[1]
    E = i[WALLS_E]
    return fview(W, WALLS_F, 8 * E).reshape(8, E), iview(W, WALLS_I, 3 * E).reshape(3, E), i[WALLS_NV]


@jitable
def _door_edges(W):
    i = W[1]
    E = i[DOORS_E]
    return fview(W, DOORS_F, 8 * E).reshape(8, E), iview(W, DOORS_I, 3 * E).reshape(3, E), i[DOORS_NV]


@jitable
def _index(W):
    i = W[1]
    C, cols = i[INDEX_CELLS], i[INDEX_COLS]
    return (fview(W, INDEX_F, 3), iview(W, INDEX_I, 2), iview(W, INDEX_ORDER, C * cols).reshape(C, cols),
            fview(W, INDEX_ROWS, 4 * C * cols).reshape(4, C, cols))


@jitable
def world_step(W, v, omega):
    """:meth:`MazeSim.step` after its checks: the actuation noise, :func:`advance`, the doors it closed."""
    f, i = W[0], W[1]
    if f[NOISE] != 0.0:
        z = W[3].standard_normal(2)
        v *= 1.0 + f[NOISE] * z[0]
        omega *= 1.0 + f[NOISE] * z[1]
    K_, n = i[K], i[CROSSED]
    closed_lines = fview(W, CLOSED_LINES, 4 * K_).reshape(K_, 2, 2)
    lines = fview(W, LINES, 4 * K_).reshape(K_, 2, 2)
    closing, order = iview(W, CLOSING, K_), iview(W, ORDER, K_)
    grid = (f[GRID_INV], i[GRID_I0], i[GRID_J0], i[GRID_NI], i[GRID_NJ])
    collided, x, y, th, dist, count = advance(
        f[X], f[Y], f[TH], v, omega, f[DT], f[RADIUS], grid, iview(W, STARTS, i[N_STARTS]),
        fview(W, ENTRIES, 5 * i[N_ENTRIES]).reshape(i[N_ENTRIES], 5), closed_lines[:n], lines,
        bview(W, CLOSED, K_), bview(W, TRANSIT, K_), closing)
    i[STEPS] += 1
    i[COLLIDED] = collided
    if not collided:
        f[ODO] += dist
        f[X], f[Y], f[TH] = x, y, th
        for q in range(count):
            order[n] = closing[q]
            for a in range(2):
                for c in range(2):
                    closed_lines[n, a, c] = lines[closing[q], a, c]
            n += 1
        i[CROSSED] = n
    return collided


@jitable
def world_done(W):
    """Completed (every door crossed), or the time limit reached."""
    f, i = W[0], W[1]
    return (i[K] > 0 and i[CROSSED] == i[K]) or i[STEPS] * f[DT] >= f[LIMIT] - TIME_SLACK


@jitable
def world_time(W):
    return W[1][STEPS] * W[0][DT]


@jitable
def world_pose(W):
    f = W[0]
    return f[X], f[Y], f[TH]


@jitable
def world_odometer(W):
    return W[0][ODO]


@jitable
def world_doors_crossed(W):
    return W[1][CROSSED]


@jitable
def world_doors_closed(W, out):
    closed = bview(W, CLOSED, W[1][K])
    for q in range(len(closed)):
        out[q] = closed[q]


@jitable
def _origin(W, offx, offy):
    """The world-frame point at robot-frame (offx, offy) (:meth:`MazeSim._origin`)."""
    f = W[0]
    x, y, th = f[X], f[Y], f[TH]
    if offx == 0.0 and offy == 0.0:
        return x, y
    c, s = math.cos(th), math.sin(th)
    return x + c * offx - s * offy, y + s * offx + c * offy


@jitable
def world_scan(W, plan, offx, offy, R, out):
    """:meth:`MazeSim.range_scan` of a uniform fan from one robot-frame point, into ``out``."""
    pf, m, reverse = plan
    ox, oy = _origin(W, offx, offy)
    th = W[0][TH]
    a = th + pf[3]
    c, d, ch, sh = math.cos(a), math.sin(a), math.cos(th), math.sin(th)
    n = len(out)
    buf = np.full(2 * n, R)
    cull = W[1][CULL] != 0
    scan_walls(_walls(W), _index(W), ox, oy, c, d, ch, sh, pf[0], pf[1], pf[2], m[0], m[1], R, cull, buf)
    scan_doors(_door_edges(W), bview(W, CLOSED, W[1][K]), ox, oy, c, d, ch, sh, pf[0], pf[1], pf[2], m[0], m[1],
               R, cull, buf)
    for k in range(n):
        r = buf[k] if buf[k] < buf[k + n] else buf[k + n]
        out[n - 1 - k if reverse else k] = r


@jitable
def world_cast(W, bearings, offx, offy, R, out):
    """:meth:`MazeSim.range_scan` of a fan from one robot-frame point that the simulator casts
    densely (:meth:`RayCaster.cast`: bearings not evenly spaced over at most 180 degrees)."""
    ox, oy = _origin(W, offx, offy)
    th = W[0][TH]
    n = len(bearings)
    ux, uy = np.empty(n), np.empty(n)
    for r in range(n):
        a = bearings[r] + th
        ux[r], uy[r] = math.cos(a), math.sin(a)
    best = cast(_walls(W), _door_edges(W), bview(W, CLOSED, W[1][K]), ox, oy, ux, uy, R)
    for r in range(n):
        out[r] = best[r]


@jitable
def world_cast_from(W, bearings, offsets, R, out):
    """:meth:`MazeSim.range_scan` with one robot-frame origin per ray (``offsets``, n x 2)."""
    f = W[0]
    x, y, th = f[X], f[Y], f[TH]
    c, s = math.cos(th), math.sin(th)
    n = len(bearings)
    ox, oy, ux, uy = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for r in range(n):
        ox[r] = x + (c * offsets[r, 0] - s * offsets[r, 1])
        oy[r] = y + (s * offsets[r, 0] + c * offsets[r, 1])
        a = bearings[r] + th
        ux[r], uy[r] = math.cos(a), math.sin(a)
    best = np.full(n, np.inf)
    closed = bview(W, CLOSED, W[1][K])
    nearest_from(_walls(W), closed, ox, oy, ux, uy, best)
    nearest_from(_door_edges(W), closed, ox, oy, ux, uy, best)
    for r in range(n):
        out[r] = best[r] if best[r] < R else R


@jitable
def world_markers(W, fov, max_range, offx, offy, rows):
    """:meth:`MazeSim.visible_markers` into ``rows`` (marker, bearing, distance, angular
    width, angular height), nearest first; how many."""
    i = W[1]
    K_, M_ = i[K], i[M]
    markers, counts = fview(W, MARKERS_F, K_ * (3 + 2 * M_)).reshape(K_, 3 + 2 * M_), iview(W, MARKERS_N, K_)
    closed, th = bview(W, CLOSED, K_), W[0][TH]
    walls, doors = _walls(W), _door_edges(W)
    ox, oy = _origin(W, offx, offy)
    half = 0.5 * fov
    n = 0
    for q in range(K_):
        if closed[q]:
            continue
        cx, cy = markers[q, 0], markers[q, 1]
        d = hypot(cx - ox, cy - oy)
        if d > max_range or d <= 1e-9:
            continue
        centre = math.atan2(cy - oy, cx - ox)
        bearing = wrap(centre - th)
        if abs(bearing) > half or not (clear_edges(walls, closed, ox, oy, cx - ox, cy - oy)
                                       and clear_edges(doors, closed, ox, oy, cx - ox, cy - oy)):
            continue
        lo = hi = wrap(math.atan2(markers[q, 4] - oy, markers[q, 3] - ox) - centre)
        for p in range(1, counts[q]):
            rel = wrap(math.atan2(markers[q, 4 + 2 * p] - oy, markers[q, 3 + 2 * p] - ox) - centre)
            lo = rel if rel < lo else lo
            hi = rel if rel > hi else hi
        k = n
        while k > 0 and rows[k - 1, 2] > d:                  # insertion: a stable sort by distance
            for c in range(5):
                rows[k, c] = rows[k - 1, c]
            k -= 1
        rows[k, 0], rows[k, 1], rows[k, 2] = q, bearing, d
        rows[k, 3], rows[k, 4] = hi - lo, 2.0 * math.atan2(0.5 * markers[q, 2], d)
        n += 1
    return n


#: The world functions this part binds, by the fused loop's names.
FUNCTIONS = {fn.__name__: fn for fn in (world_step, world_done, world_time, world_pose, world_odometer,
                                        world_doors_crossed, world_doors_closed, world_scan, world_cast,
                                        world_cast_from, world_markers)}
