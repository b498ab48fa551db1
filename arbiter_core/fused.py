"""The fused path: the rest of an episode run as one compiled loop, when every component offers a part.

The plugin path (:class:`arbiter_core.episode.Episode` stepping the Python components) is
the reference. A built-in component may also offer a *fused part*: the same behaviour as
numba-compilable functions over arrays, under the names the loop below calls. When the
world, the robot and the arbiter of an episode all offer one, :func:`run` links the parts
into one compiled loop (:func:`arbiter_core.kernels.compiled`, the parts' functions bound
to those names) and runs the episode's remaining iterations in it. The Python components are
set up by the plugin path and written back by their parts afterwards, so the episode's result
is the one the plugin path gives, to the bit (``tests/test_fused.py`` holds both paths to it).

The parts, and the functions each binds (the first argument is the part's own state tuple):

* world, from ``sim.fused_world()``: ``world_step(W, v, omega) -> collided``,
  ``world_done(W)``, ``world_time(W)``, ``world_pose(W) -> (x, y, theta)``,
  ``world_odometer(W)``, ``world_doors_crossed(W)``, ``world_doors_closed(W, out)``; and what
  the robot's sensors ask of it (the maze's ``world_scan``, ``world_cast_from``,
  ``world_markers``: its part's documentation);
* robot, from ``RobotSpec.fused(world, sensors, detector, antibodies, reinforcer, readings,
  presentation)`` (the episode's current readings and presentation):
  ``robot_presentation(R, presenting) -> dominant`` (the current presentation),
  ``robot_command(R, W, chosen, k) -> (v, omega)`` (physics step k of the iteration),
  ``robot_sense(R, W)`` (the readings after the iteration), ``robot_score(R, chosen,
  collided, doors, distance, elapsed, dominant) -> tau``, ``robot_advance(R, W, done)`` (the
  readings after become the readings before; a new presentation unless done); the paper's
  robot model gives them to every robot (:mod:`arbiter_core.robotkit.fused`), each robot
  binding its own sensors' reads beside them;
* arbiter, from ``arbiter.fused(network)``: ``arbiter_select(A, P, I, C, S1, dominant, presenting,
  last_tau, rng) -> (alpha, chosen, status)``; status 0, or :data:`OVERFLOW`.

A part's builder returns None for anything it does not reproduce exactly (a subclass, an
option it does not know); the episode then stays on the plugin path. ``ARBITER_FUSED=0``
(or ``ARBITER_KERNELS=numpy``) keeps every episode there.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import kernels
from .immune import match

#: Status of a loop that ended because the network's concentrations overflowed.
OVERFLOW = 1
#: Status of a loop that ended because the arbiter chose an antibody out of range.
OUT_OF_RANGE = 2
#: Status of a loop that ran out of trace rows (a bound that should always hold did not).
TRACE_FULL = 3
#: Columns of the integer trace and the counters (see :func:`episode_loop`).
ITERATIONS, MU, STALLS, STALL_ITERS, STALL_DIFFS, COLLISIONS, WAS_STALLED, CHOSEN = range(8)


@dataclass
class FusedPart:
    """One component's compiled part: the functions it binds (by the loop's names), the state
    tuple they take first, and ``finish(state)``, which writes the state back into the Python
    component when the loop ends."""

    functions: Mapping[str, Any]
    state: tuple
    finish: Callable[[], None] = lambda: None
    #: What else the part offers the other parts (a world's scan plans, for instance).
    offers: Mapping[str, Callable] = field(default_factory=dict)


def episode_loop(W, R, A, P, I, C, rng, last_tau, p_max, n_steps, stall, counts, usage,
                 tr_f, tr_i, tr_C, tr_S1, tr_doors, record):
    """Iterations until the world is done, as :meth:`Episode.step` runs them; 0, or the status
    that stopped it. ``counts`` (:data:`ITERATIONS` ...) and ``usage`` are the episode's
    counters, updated in place; ``last_tau`` (one element, NaN for none) the previous RL
    score. With ``record``, row q of the trace is iteration q of this loop: ``tr_f`` time, x,
    y, theta, tau; ``tr_i`` presenting (bit j for antigen j), dominant, alpha, chosen,
    collided, stalled; ``tr_C`` the concentrations after the selection; ``tr_S1`` S1;
    ``tr_doors`` the doors closed at the iteration's start. (The ``world_*``, ``robot_*``
    and ``arbiter_select`` it calls are the parts' functions, bound when it is compiled.)"""
    N, L = P.shape
    presenting = np.zeros(L, dtype=np.bool_)
    others = np.empty(L, dtype=np.int64)
    S1 = np.empty(N)
    row = 0
    while not world_done(W):
        if record and row >= tr_f.shape[0]:
            return TRACE_FULL
        t0 = world_time(W)
        x0, y0, th0 = world_pose(W)
        doors0, odo0 = world_doors_crossed(W), world_odometer(W)
        if record:
            world_doors_closed(W, tr_doors[row])
        d = robot_presentation(R, presenting)
        m = 0
        for j in range(L):
            if presenting[j] and j != d:
                others[m] = j
                m += 1
        match(P, d, others[:m], S1)                                  # Eq. 6
        alpha, chosen, status = arbiter_select(A, P, I, C, S1, d, presenting, last_tau[0], rng)
        if status:
            return status
        if not 0 <= chosen < N:
            counts[CHOSEN] = chosen
            return OUT_OF_RANGE
        collided = False
        for k in range(n_steps):
            v, omega = robot_command(R, W, chosen, k)
            collided |= world_step(W, v, omega)
            if world_done(W):
                break
        robot_sense(R, W)
        tau = robot_score(R, chosen, collided, world_doors_crossed(W) - doors0,
                          world_odometer(W) - odo0, world_time(W) - t0, d)
        value = P[chosen, d] + tau                                   # Eq. 14
        value = value if value > 0.0 else 0.0
        P[chosen, d] = value if value < p_max else p_max
        last_tau[0] = tau
        stalled = False
        bits = 0
        for j in range(L):
            if presenting[j]:
                bits |= 1 << j
                stalled = stalled or stall[j]
        _count(counts, usage, stalled, chosen, alpha, collided)
        if record:
            tr_f[row, 0], tr_f[row, 1], tr_f[row, 2], tr_f[row, 3], tr_f[row, 4] = t0, x0, y0, th0, tau
            tr_i[row, 0], tr_i[row, 1], tr_i[row, 2], tr_i[row, 3] = bits, d, alpha, chosen
            tr_i[row, 4], tr_i[row, 5] = collided, stalled
            for i in range(N):                 # element by element: no broadcasting machinery to compile
                tr_C[row, i], tr_S1[row, i] = C[i], S1[i]
        row += 1
        robot_advance(R, W, world_done(W))
    return 0


@kernels.jitable
def _count(counts, usage, stalled, chosen, alpha, collided):
    """The episode's counters after one iteration (as :meth:`Episode.step` keeps them)."""
    if stalled and not counts[WAS_STALLED]:
        counts[STALLS] += 1
    counts[WAS_STALLED] = stalled
    counts[ITERATIONS] += 1
    usage[chosen] += 1
    differs = chosen != alpha
    counts[MU] += differs
    if stalled:
        counts[STALL_ITERS] += 1
        counts[STALL_DIFFS] += differs
    counts[COLLISIONS] += collided


class Heaps:
    """A part's arrays packed into one float64, one int64 and one bool array.

    numba flattens every argument, so a state tuple of many arrays makes each function that
    takes it compile several times slower than one of a few arrays. A part therefore keeps
    its scalars at fixed places at the start of the float and int heaps and its arrays after
    them; :meth:`put` copies an array in, records its offset at a fixed place of the int
    heap's header (``slot``), and :meth:`build` returns the heaps and a view of each array in
    them (the compiled functions rebuild the same views from the offsets)."""

    def __init__(self, n_floats: int, n_ints: int):
        self.used = {np.float64: n_floats, np.int64: n_ints, np.bool_: 0}
        self.arrays: list[tuple[int | None, Any, int, np.ndarray]] = []

    def put(self, slot: int | None, array: Any, dtype: Any) -> int:
        """Place ``array`` (as ``dtype``) in its heap; its offset goes to int slot ``slot``."""
        a = np.ascontiguousarray(array, dtype=dtype)
        offset = self.used[dtype]
        self.used[dtype] += a.size
        self.arrays.append((slot, dtype, offset, a))
        return offset

    def build(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray]]:
        heaps = {t: np.zeros(n, dtype=t) for t, n in self.used.items()}
        views = []
        for slot, t, offset, a in self.arrays:
            view = heaps[t][offset:offset + a.size].reshape(a.shape)
            view[...] = a
            if slot is not None:
                heaps[np.int64][slot] = offset
            views.append(view)
        return heaps[np.float64], heaps[np.int64], heaps[np.bool_], views


@kernels.jitable
def fview(S, slot, size):
    """Float array ``slot`` of a part's state ``S`` (float heap, int heap, bool heap, ...), flat:
    ``size`` elements from the offset that int slot ``slot`` holds (:class:`Heaps`)."""
    o = S[1][slot]
    return S[0][o:o + size]


@kernels.jitable
def iview(S, slot, size):
    """Int array ``slot`` of ``S``, flat (as :func:`fview`)."""
    o = S[1][slot]
    return S[1][o:o + size]


@kernels.jitable
def bview(S, slot, size):
    """Bool array ``slot`` of ``S``, flat (as :func:`fview`)."""
    o = S[1][slot]
    return S[2][o:o + size]


@dataclass
class FusedRun:
    """What the loop left: its status, the counters, and the trace rows (``rows`` of them)."""

    status: int
    counts: np.ndarray
    usage: np.ndarray
    last_tau: float | None
    rows: int
    trace: dict[str, np.ndarray]


def parts(episode: Any) -> tuple[FusedPart, FusedPart, FusedPart] | None:
    """The world's, robot's and arbiter's parts of ``episode``, or None where one has none
    (or the fused path is off, or an observer watches every iteration)."""
    if not kernels.fused_path() or episode.network is None or episode.arbiter is None or episode.observed:
        return None
    offer = getattr(episode.sim, "fused_world", None)
    world = offer() if callable(offer) else None
    build = getattr(episode.spec, "fused", None)
    if world is None or build is None:
        return None
    robot = build(world, episode.sensors, episode.detector, episode.antibodies, episode.reinforcer,
                  episode.readings, episode.presentation)
    offer = getattr(episode.arbiter, "fused", None)
    arbiter = offer(episode.network) if callable(offer) and robot is not None else None
    return None if arbiter is None else (world, robot, arbiter)


def run(episode: Any, found: tuple[FusedPart, FusedPart, FusedPart]) -> FusedRun:
    """The rest of ``episode`` in the compiled loop linked from ``found``'s parts; every part's
    state written back into its component afterwards."""
    world, robot, arbiter = found
    loop = kernels.compiled(episode_loop, {**world.functions, **robot.functions, **arbiter.functions})
    net, sim = episode.network, episode.sim
    N, L = net.paratope.shape
    rows = _capacity(sim, episode.n_steps) if episode.record_trace else 0
    K = len(getattr(sim, "doors_closed", ()))
    trace = {"f": np.zeros((rows, 5)), "i": np.zeros((rows, 6), dtype=np.int64), "C": np.zeros((rows, N)),
             "S1": np.zeros((rows, N)), "doors": np.zeros((rows, K), dtype=np.bool_)}
    counts = np.zeros(8, dtype=np.int64)
    counts[:7] = episode.counters()
    usage = np.array(episode.usage, dtype=np.int64)
    stall = np.array([j in episode.detector.stall_antigens for j in range(L)], dtype=np.bool_)
    last_tau = np.array([np.nan if net.last_tau is None else float(net.last_tau)])
    status = loop(world.state, robot.state, arbiter.state, net.paratope, net.idiotope, net.concentrations,
                  episode.rng, last_tau, float(episode.p_max), int(episode.n_steps), stall, counts, usage,
                  trace["f"], trace["i"], trace["C"], trace["S1"], trace["doors"], bool(episode.record_trace))
    for part in found:
        part.finish()
    done = int(counts[ITERATIONS]) - int(episode.counters()[ITERATIONS])
    tau = None if np.isnan(last_tau[0]) else float(last_tau[0])
    return FusedRun(int(status), counts, usage, tau, done if episode.record_trace else 0, trace)


def _capacity(sim: Any, n_steps: int) -> int:
    """An upper bound on the iterations left: each but the last takes ``n_steps`` steps of dt."""
    left = max(0.0, float(sim.time_limit) - float(sim.time))
    return int(left / (n_steps * float(sim.dt))) + 2
