"""The episode loop: sense, detect antigens, arbitrate, act, score, reinforce.

One iteration lasts ``delta`` seconds (0.5 s: the paper scores an action's result
half a second later), i.e. ``delta / dt`` physics steps of the world.
"""
from __future__ import annotations

import os
from collections.abc import Collection, Mapping
from typing import Any

import numpy as np

from . import fused, kernels
from .errors import ArbiterInputError
from .immune import OVERFLOW_MESSAGE, matching, reinforce
from .interfaces import Arbiter, IterationOutcome, RobotSpec
from .network import ImmuneNetwork, Presentation, Selection, as_matrix
from .protocols import SENSING_PROTOCOLS, DoorStates, offered, unserved
from .records import EpisodeInfo, EpisodeResult
from .registry import Registry, get_registry
from .trace import IterationRecord, TraceRecords
from .validation import check_integer, check_number, is_finite_number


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
                 notify: bool = True, absent: Collection[str] = ()):
        reg = registry or get_registry()
        spec: RobotSpec = reg.get("robot", robot)
        components = dict(components or {})
        delta = spec.delta if delta is None else delta
        check_number("delta", delta, low=0.0, strict_low=True)
        if time_limit is not None:
            check_number("time_limit", time_limit, low=0.0, strict_low=True)
        seed = check_integer("seed", seed, low=0)

        sim, world_name = open_world(reg, world, spec, time_limit, world_options)
        dt = check_number("dt", sim.dt, low=0.0, strict_low=True)
        steps = delta / dt
        if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
            raise ArbiterInputError(f"delta: expected a multiple of the world's dt={dt:g} s, got {delta:g}")
        self.sensors, self.detector, self.antibodies, self.reinforcer = make_robot(reg, spec, components, absent)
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
        check_served(sim, world_name, spec, self.sensors)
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
        match = None if self.network is None else matching(self.network, presentation)   # Eq. 6, once
        if chosen is None:
            if self.arbiter is None:
                raise ArbiterInputError("chosen: expected an antibody index when the episode has no arbiter")
            selection: Selection = self.arbiter.choose(self.network, match, self.rng)
        else:
            selection = Selection(match.alpha if match is not None else int(chosen), int(chosen))
        chosen = selection.chosen
        if not 0 <= chosen < N:
            raise ArbiterInputError(f"arbiter {self.arbiter_name!r} chose antibody {chosen}, expected 0..{N - 1}")
        antibody = self.antibodies[chosen]
        antibody.start(readings)
        needs = [name for name in antibody.needs if name in self.sensors]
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
            None if match is None else tuple(match.S1.tolist()), closed0)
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


def make_robot(reg: Registry, spec: RobotSpec, components: Mapping[str, Mapping[str, Any]],
               absent: Collection[str] = ()) -> tuple[Any, ...]:
    """The robot's sensors (by name), detector, antibodies (Table 2 order) and reinforcer,
    each created with its ``components`` parameters; every antibody's ``needs`` checked.
    The ``absent`` sensors (each one the robot lists as ``optional``) are left out."""
    unknown = set(components) - set(spec.sensors) - {spec.detector, spec.reinforcer} - set(spec.antibodies)
    if unknown:
        raise ArbiterInputError(f"components: unknown component {sorted(unknown)[0]!r} of robot {spec.name!r}")
    absent = check_absent(spec, absent)

    def make(kind: str, name: str) -> Any:
        return reg.create(kind, name, **dict(components.get(name, {})))

    sensors = {name: make("sensor", name) for name in spec.sensors if name not in absent}
    detector = make("detector", spec.detector)
    antibodies = [make("antibody", name) for name in spec.antibodies]
    for name, antibody in zip(spec.antibodies, antibodies):
        missing = [n for n in antibody.needs if n not in sensors and n not in absent]
        if missing:
            raise ArbiterInputError(
                f"robot {spec.name!r}: antibody {name!r} needs sensor {missing[0]!r}, "
                f"which the robot does not have (sensors: {', '.join(spec.sensors)})")
    return sensors, detector, antibodies, make("reinforcer", spec.reinforcer)


def check_absent(spec: RobotSpec, absent: Collection[str]) -> frozenset[str]:
    """``absent`` as a set of the robot's optional sensors, or an input error naming the one
    the robot cannot run without."""
    if isinstance(absent, str):
        absent = (absent,)
    for name in absent:
        if name not in spec.optional:
            can = ", ".join(spec.optional) or "none"
            raise ArbiterInputError(f"absent: robot {spec.name!r} cannot run without sensor {name!r} "
                                    f"(the sensors it can run without: {can})")
    return frozenset(absent)


def check_served(world: Any, world_name: str, spec: RobotSpec, sensors: Mapping[str, Any]) -> None:
    """One input error, before the run, if ``world`` cannot serve every protocol the robot's
    ``sensors`` require (:func:`~arbiter_core.protocols.unserved`)."""
    missing = unserved(world, sensors)
    if not missing:
        return
    needs = "; ".join(f"sensor {name!r} needs {proto.__name__} ({SENSING_PROTOCOLS.get(proto, 'a world query')})"
                      for name, proto in missing)
    offers = ", ".join(p.__name__ for p in offered(world)) or "none of them"
    hint = f" (it can run without: {', '.join(spec.optional)})" if spec.optional else ""
    raise ArbiterInputError(f"world {world_name!r} cannot serve robot {spec.name!r}: {needs}; "
                            f"the world offers {offers}{hint}")


def make_network(paratope: Any | None, idiotope: Any | None, shape: tuple[int, int],
                 p_max: float) -> ImmuneNetwork | None:
    """The episode's network from a copy of ``paratope`` (N x L) and ``idiotope``, by the
    rule of :class:`~arbiter_core.network.ImmuneNetwork` (Table 3 is the default only for
    16 x 8). None without a paratope."""
    if paratope is None:
        return None
    P0 = as_matrix("paratope", paratope, shape=shape, low=0.0, high=p_max)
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
            if not is_finite_number(value):
                raise ArbiterInputError(f"{where}: {key}: expected a finite number or None, got {value!r}")
            value = float(value)
        out[key] = value
    return out


def run_episode(world: Any, arbiter: str | Arbiter, paratope: Any, seed: int, *,
                robot: str, idiotope: Any | None = None,
                arbiter_params: Mapping[str, Any] | None = None, time_limit: float | None = None,
                delta: float | None = None, world_options: Mapping[str, Any] | None = None,
                components: Mapping[str, Mapping[str, Any]] | None = None, p_max: float = 1.0,
                record_trace: bool = True, run_id: str | None = None, registry: Registry | None = None,
                notify: bool = True, absent: Collection[str] = ()) -> EpisodeResult:
    """Run one episode of ``arbiter`` driving ``robot`` (a registered robot's name) in ``world``
    to its end.

    ``world`` is a registered world name, a world file path or a ready Simulation;
    ``arbiter`` a registered name (created with ``arbiter_params``) or an instance.
    ``paratope`` is the initial P (N x L, values in [0, ``p_max``]); it is copied, never
    modified. ``idiotope`` defaults to Table 3 for a 16 x 8 network
    (:func:`~arbiter_core.network.default_idiotope`). ``time_limit`` overrides the world's;
    ``delta`` is the iteration length, a multiple of the world's dt (default: the robot's);
    ``world_options`` go to the world's factory; ``components`` are constructor parameters
    per component name, e.g. ``{"laser": {"noise": 0.0}}``. ``record_trace`` keeps every
    :class:`IterationRecord`; ``run_id`` names the run to observers; ``registry`` defaults
    to the process-wide one; with ``notify`` false no observer hook is called. ``absent`` names sensors the robot
    lists as ``optional`` to run without: their antigens never present.
    The seed fixes everything random: sensor noise, actuation noise and the
    arbiter's draws.
    """
    kernels.check()
    kernels.settle()
    return Episode(world, arbiter, paratope, seed, robot=robot, idiotope=idiotope, arbiter_params=arbiter_params,
                   time_limit=time_limit, delta=delta, world_options=world_options, components=components,
                   p_max=p_max, record_trace=record_trace, run_id=run_id, registry=registry,
                   notify=notify, absent=absent).run()
