"""The episode loop: sense, detect antigens, arbitrate, act, score, reinforce.

One iteration lasts ``delta`` seconds (0.5 s: the paper scores an action's result
half a second later), i.e. ``delta / dt`` physics steps of the world.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import fused, kernels
from .errors import ArbiterInputError
from .immune import OVERFLOW_MESSAGE, check_presentation, reinforce, strength_of_match
from .interfaces import Arbiter, IterationOutcome, RobotSpec
from .network import TABLE3_IDIOTOPE, ImmuneNetwork, Presentation, Selection, as_matrix
from .protocols import DoorStates
from .registry import Registry, check_params, get_registry
from .trace import IterationRecord, TraceRecords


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


def _seed_streams(seed: int) -> dict[str, np.random.Generator]:
    """Independent generators for the world, the sensors and the arbiter, from one seed."""
    world_ss, sensor_ss, arbiter_ss = np.random.SeedSequence(seed).spawn(3)
    return {"world": int(world_ss.generate_state(1)[0]),
            "sensors": np.random.default_rng(sensor_ss),
            "arbiter": np.random.default_rng(arbiter_ss)}


class Episode:
    """One episode, stepped one iteration at a time (:func:`run_episode` runs it to the end).

    Build it with the same arguments as :func:`run_episode`. :meth:`step` runs one
    iteration: the arbiter selects (or, with ``chosen``, the caller forces an
    antibody, as a Gymnasium agent does), the antibody runs for ``delta``, the
    reinforcer scores it and P is reinforced. With ``arbiter=None`` every step
    must be given ``chosen`` and there is no network to reinforce.
    """

    def __init__(self, world: Any, arbiter: str | Arbiter | None, paratope: Any | None, seed: int, *,
                 robot: str, idiotope: Any | None = None,
                 arbiter_params: Mapping[str, Any] | None = None,
                 time_limit: float | None = None, delta: float | None = None,
                 world_options: Mapping[str, Any] | None = None,
                 components: Mapping[str, Mapping[str, Any]] | None = None,
                 p_max: float = 1.0, record_trace: bool = True,
                 run_id: str | None = None, registry: Registry | None = None,
                 notify: bool = True):
        reg = registry or get_registry()
        spec: RobotSpec = reg.get("robot", robot)
        components = dict(components or {})
        delta = spec.delta if delta is None else delta
        _check_positive("delta", delta)
        if time_limit is not None:
            _check_positive("time_limit", time_limit)
        seed = _check_seed(seed)

        sim, world_name = open_world(reg, world, spec, time_limit, world_options)
        dt = float(sim.dt)
        _check_positive("dt", dt)
        steps = delta / dt
        if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
            raise ArbiterInputError(f"delta: expected a multiple of the world's dt={dt:g} s, got {delta:g}")
        self.sensors, self.detector, self.antibodies, self.reinforcer = make_robot(reg, spec, components)
        if isinstance(arbiter, str):
            arbiter_name = arbiter
            self.arbiter: Arbiter | None = reg.create("arbiter", arbiter, **dict(arbiter_params or {}))
        else:
            self.arbiter = arbiter
            arbiter_name = getattr(arbiter, "name", type(arbiter).__name__) if arbiter is not None else "external"

        self.network = make_network(paratope, idiotope, (len(self.antibodies), len(self.detector.antigens)), p_max)
        if self.network is None and self.arbiter is not None:
            raise ArbiterInputError("paratope: expected an N x L matrix when an arbiter selects")
        self.initial_paratope = None if self.network is None else self.network.paratope.copy()

        self.spec, self.sim, self.seed, self.p_max = spec, sim, seed, p_max
        self.world_name, self.arbiter_name = world_name, arbiter_name
        self.n_steps = int(round(steps))
        self.record_trace = record_trace
        self._trace_doors = record_trace and isinstance(sim, DoorStates)
        streams = _seed_streams(seed)
        sim.reset(seed=streams["world"])
        for s in self.sensors.values():
            s.reset(streams["sensors"])
        self.detector.reset()
        self.reinforcer.reset()
        self.rng = streams["arbiter"]
        if self.arbiter is not None:
            self.arbiter.reset(self.network, self.rng)

        self._registry = reg if notify else None
        self._observe = notify and reg.observed("arbiter_iteration")
        self.info = EpisodeInfo(world_name, arbiter_name, spec.name, seed, run_id, tuple(spec.antibodies),
                                tuple(self.detector.antigens))
        if self._registry is not None:
            self._registry.notify("arbiter_episode_start", episode=self.info)

        self._stall_antigens = self.detector.stall_antigens
        self._keep_conc = bool(self.arbiter is not None and self.arbiter.uses_concentrations)
        self.readings: dict[str, Any] = {name: s.read(sim) for name, s in self.sensors.items()}
        self.presentation: Presentation = self.detector.detect(self.readings)
        self.trace: list[IterationRecord] = []
        self.usage = [0] * len(self.antibodies)
        self.iterations = self.mu = self.stalls = self.stall_iters = self.stall_diffs = self.collisions = 0
        self._was_stalled = False
        self._ended = False

    @property
    def done(self) -> bool:
        """True once the world is completed or out of time."""
        return self.sim.done

    @property
    def observed(self) -> bool:
        """Whether an observer hook watches every iteration (``arbiter_iteration``)."""
        return bool(self._observe)

    def counters(self) -> tuple[int, ...]:
        """(iterations, mu, stalls, stall iterations, stall differences, collisions, stalled in
        the last iteration), as :meth:`step` keeps them."""
        return (self.iterations, self.mu, self.stalls, self.stall_iters, self.stall_diffs, self.collisions,
                int(self._was_stalled))

    def step(self, chosen: int | None = None) -> IterationRecord:
        """Run one iteration and return its record (kept in the trace if ``record_trace``)."""
        sim, readings, presentation = self.sim, self.readings, self.presentation
        N = len(self.antibodies)
        t0, pose0, doors0, odo0 = sim.time, sim.pose, sim.doors_crossed, sim.odometer
        closed0 = tuple(sim.doors_closed) if self._trace_doors else None
        S1 = None
        if self.network is not None:
            check_presentation(self.network, presentation)
            S1 = strength_of_match(self.network.paratope, presentation)
        if chosen is None:
            if self.arbiter is None:
                raise ArbiterInputError("chosen: expected an antibody index when the episode has no arbiter")
            selection: Selection = self.arbiter.select(self.network, presentation, self.rng)
        else:
            alpha = int(np.argmax(S1)) if S1 is not None else int(chosen)
            selection = Selection(alpha, int(chosen))
        chosen = selection.chosen
        if not 0 <= chosen < N:
            raise ArbiterInputError(f"arbiter {self.arbiter_name!r} chose antibody {chosen}, expected 0..{N - 1}")
        antibody = self.antibodies[chosen]
        antibody.start(readings)
        needs = antibody.needs
        fresh = dict(readings) if needs else readings
        readers = [(name, self.sensors[name].read) for name in needs]
        command, advance = antibody.command, sim.step
        collided = False
        for k in range(self.n_steps):
            if k:
                for name, read in readers:
                    fresh[name] = read(sim)
            v, omega = command(fresh)
            collided |= bool(advance(v, omega))
            if sim.done:
                break
        after = {name: s.read(sim) for name, s in self.sensors.items()}
        outcome = IterationOutcome(chosen, collided, sim.doors_crossed - doors0,
                                   sim.odometer - odo0, sim.time - t0)
        tau = float(self.reinforcer.score(readings, after, presentation, outcome))
        if self.network is not None:
            reinforce(self.network, selection, presentation.dominant, tau, p_max=self.p_max)

        stalled = not self._stall_antigens.isdisjoint(presentation.presenting)
        if stalled and not self._was_stalled:
            self.stalls += 1
        self._was_stalled = stalled
        self.iterations += 1
        self.usage[chosen] += 1
        differs = chosen != selection.alpha
        self.mu += differs
        if stalled:
            self.stall_iters += 1
            self.stall_diffs += differs
        self.collisions += collided
        record = IterationRecord(
            self.iterations - 1, t0, pose0, tuple(sorted(presentation.presenting)), presentation.dominant,
            selection.alpha, chosen, tau, collided, stalled,
            tuple(self.network.concentrations.tolist()) if self._keep_conc else None,
            None if S1 is None else tuple(S1.tolist()), closed0)
        if self.record_trace:
            self.trace.append(record)
        if self._observe:
            self._registry.notify("arbiter_iteration", episode=self.info, record=record)
        self.readings = after
        if not sim.done:
            self.presentation = self.detector.detect(after)
        return record

    def run(self) -> EpisodeResult:
        """Step until the episode is done and return its result: in one compiled loop where
        every component offers a fused part (:mod:`arbiter_core.fused`), else by :meth:`step`;
        both give the same result."""
        found = None if self.sim.done else fused.parts(self)
        if found is not None:
            self._absorb(fused.run(self, found))
        while not self.sim.done:
            self.step()
        return self.result()

    def _absorb(self, out: fused.FusedRun) -> None:
        """The counters and trace the fused loop left, as :meth:`step` would have kept them."""
        if out.status == fused.OVERFLOW:
            raise ArbiterInputError(OVERFLOW_MESSAGE)
        if out.status == fused.OUT_OF_RANGE:
            N = len(self.antibodies)
            raise ArbiterInputError(f"arbiter {self.arbiter_name!r} chose antibody "
                                    f"{int(out.counts[fused.CHOSEN])}, expected 0..{N - 1}")
        if out.status:
            raise RuntimeError(f"the fused episode loop stopped with status {out.status}")
        (self.iterations, self.mu, self.stalls, self.stall_iters, self.stall_diffs, self.collisions,
         was) = (int(c) for c in out.counts[:7])
        self._was_stalled = bool(was)
        self.usage = [int(u) for u in out.usage]
        self.network.last_tau = out.last_tau
        if out.rows:
            block = {k: v[:out.rows] for k, v in out.trace.items()}
            block["C"] = block["C"] if self._keep_conc else None
            block["doors"] = block["doors"] if self._trace_doors else None
            self.trace = TraceRecords(list(self.trace), block, self.network.paratope.shape[1])

    def result(self) -> EpisodeResult:
        """The result so far (call once done); notifies ``arbiter_episode_end`` the first time."""
        sim = self.sim
        paratope = self.network.paratope.copy() if self.network is not None else np.zeros((0, 0))
        result = EpisodeResult(
            world=self.world_name, arbiter=self.arbiter_name, seed=self.seed,
            T=float(sim.time), stalls=self.stalls, completed=bool(sim.completed), iterations=self.iterations,
            mu_count=self.mu, stall_iterations=self.stall_iters, stall_differences=self.stall_diffs,
            initial_paratope=self.initial_paratope,
            collisions=self.collisions, doors_crossed=int(sim.doors_crossed), antibody_usage=list(self.usage),
            final_paratope=paratope, trace=self.trace, arbiter_statistics=self._arbiter_statistics(),
            final_pose=tuple(float(v) for v in sim.pose), final_doors_closed=_doors_closed(sim))
        if self._registry is not None and not self._ended:
            self._ended = True
            self._registry.notify("arbiter_episode_end", episode=self.info, result=result)
        return result

    def _arbiter_statistics(self) -> dict[str, float | None]:
        return {} if self.arbiter is None else check_statistics(self.arbiter_name, self.arbiter.statistics())


def _doors_closed(sim: Any) -> tuple[bool, ...] | None:
    """The world's closed doors where it tells them (:class:`~arbiter_core.protocols.DoorStates`)."""
    return tuple(bool(c) for c in sim.doors_closed) if isinstance(sim, DoorStates) else None
def open_world(reg: Registry, world: Any, spec: RobotSpec, time_limit: float | None,
               world_options: Mapping[str, Any] | None) -> tuple[Any, str]:
    """The episode's Simulation and its name: a registered world or file opened with the
    robot's radius and ``time_limit``, or a ready Simulation (its time limit set)."""
    options = dict(world_options or {})
    options.setdefault("robot_radius", spec.radius)
    if time_limit is not None:
        options["time_limit"] = time_limit
    if isinstance(world, (str, os.PathLike)):
        name = os.fspath(world)
        return reg.open_world(name, **options), name
    if time_limit is not None:
        world.time_limit = time_limit
    return world, getattr(world, "name", type(world).__name__)


def make_robot(reg: Registry, spec: RobotSpec, components: Mapping[str, Mapping[str, Any]]) -> tuple[Any, ...]:
    """The robot's sensors (by name), detector, antibodies (Table 2 order) and reinforcer,
    each created with its ``components`` parameters; every antibody's ``needs`` checked."""
    unknown = set(components) - set(spec.sensors) - {spec.detector, spec.reinforcer} - set(spec.antibodies)
    if unknown:
        raise ArbiterInputError(f"components: unknown component {sorted(unknown)[0]!r} of robot {spec.name!r}")

    def make(kind: str, name: str) -> Any:
        return reg.create(kind, name, **dict(components.get(name, {})))

    sensors = {name: make("sensor", name) for name in spec.sensors}
    detector = make("detector", spec.detector)
    antibodies = [make("antibody", name) for name in spec.antibodies]
    for name, antibody in zip(spec.antibodies, antibodies):
        missing = [n for n in antibody.needs if n not in sensors]
        if missing:
            raise ArbiterInputError(
                f"robot {spec.name!r}: antibody {name!r} needs sensor {missing[0]!r}, "
                f"which the robot does not have (sensors: {', '.join(spec.sensors)})")
    return sensors, detector, antibodies, make("reinforcer", spec.reinforcer)


def make_network(paratope: Any | None, idiotope: Any | None, shape: tuple[int, int],
                 p_max: float) -> ImmuneNetwork | None:
    """The episode's network from a copy of ``paratope`` (N x L); the idiotope defaults to
    Table 3 for 16 x 8, else zeros. None without a paratope."""
    if paratope is None:
        return None
    P0 = as_matrix("paratope", paratope, shape=shape, low=0.0, high=p_max)
    if idiotope is None:
        idiotope = TABLE3_IDIOTOPE if shape == TABLE3_IDIOTOPE.shape else np.zeros(shape)
    return ImmuneNetwork(P0.copy(), idiotope, p_max=p_max)


def check_statistics(arbiter: str, statistics: Any) -> dict[str, float | None]:
    """An arbiter's :meth:`~Arbiter.statistics` as a dict of names -> finite floats or None,
    or an :class:`ArbiterInputError` naming the arbiter and the bad entry."""
    where = f"arbiter {arbiter!r}: statistics()"
    if not isinstance(statistics, Mapping):
        raise ArbiterInputError(f"{where}: expected a mapping of name -> number, got {type(statistics).__name__}")
    out: dict[str, float | None] = {}
    for key, value in statistics.items():
        if not isinstance(key, str) or not key.isidentifier():
            raise ArbiterInputError(f"{where}: expected names as keys, got {key!r}")
        if value is not None:
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) \
                    or not math.isfinite(value):
                raise ArbiterInputError(f"{where}: {key}: expected a finite number or None, got {value!r}")
            value = float(value)
        out[key] = value
    return out


def run_episode(world: Any, arbiter: str | Arbiter, paratope: Any, seed: int, *, robot: str,
                **options: Any) -> EpisodeResult:
    """Run one episode of ``arbiter`` driving a robot in ``world`` to its end.

    ``world`` is a registered world name, a world file path or a ready Simulation;
    ``arbiter`` a registered name (with ``arbiter_params``) or an instance.
    ``paratope`` is the initial P (N x L, values in [0, 1]); it is copied, never
    modified. ``idiotope`` defaults to Table 3 when the shape is 16 x 8, else zeros.
    ``robot`` (keyword, required) is a registered robot's name. Keyword options: ``idiotope``,
    ``arbiter_params``, ``time_limit``, ``delta`` (iteration length, a multiple of
    the world's dt), ``world_options``, ``components`` (constructor parameters per
    component name, e.g. ``{"laser": {"noise": 0.0}}``), ``p_max``,
    ``record_trace``, ``run_id``, ``registry``, ``notify`` (call observer hooks).
    The seed fixes everything random: sensor noise, actuation noise and the
    arbiter's draws.
    """
    kernels.check()
    check_params("run_episode", Episode.__init__, options)
    return Episode(world, arbiter, paratope, seed, robot=robot, **options).run()


def _check_positive(name: str, value: Any) -> None:
    try:
        ok = float(value) > 0 and math.isfinite(float(value))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ArbiterInputError(f"{name}: expected a positive number, got {value!r}")


def _check_seed(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ArbiterInputError(f"seed: expected a non-negative integer, got {seed!r}")
    return int(seed)
