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

from .errors import ArbiterInputError
from .immune import check_presentation, reinforce
from .interfaces import Arbiter, IterationOutcome, RobotSpec
from .network import ImmuneNetwork, Presentation, Selection, as_matrix
from .registry import Registry, get_registry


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


@dataclass(frozen=True, slots=True)
class IterationRecord:
    """One iteration, as it happened."""

    index: int
    time: float                      # simulated time at the iteration's start (s)
    pose: tuple[float, float, float]  # pose at the iteration's start
    presenting: tuple[int, ...]
    dominant: int
    alpha: int
    chosen: int
    tau: float
    collided: bool
    stalled: bool                    # a stall antigen presented in this iteration
    concentrations: tuple[float, ...] | None


@dataclass
class EpisodeResult:
    """The outcome of one episode.

    ``T`` is the task time (the time the last door was crossed, or the time
    limit), ``stalls`` is sigma (the number of stall episodes), ``mu_count`` the
    number of iterations with chosen != alpha. The trace holds one
    :class:`IterationRecord` per iteration when recorded.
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
    trace: list[IterationRecord] = field(default_factory=list)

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

    def trace_arrays(self) -> dict[str, np.ndarray]:
        """The trace as columns of numpy arrays (time, x, y, theta, dominant, alpha, chosen, tau, ...)."""
        t = self.trace
        out = {
            "time": np.array([r.time for r in t]),
            "x": np.array([r.pose[0] for r in t]),
            "y": np.array([r.pose[1] for r in t]),
            "theta": np.array([r.pose[2] for r in t]),
            "dominant": np.array([r.dominant for r in t], dtype=int),
            "alpha": np.array([r.alpha for r in t], dtype=int),
            "chosen": np.array([r.chosen for r in t], dtype=int),
            "tau": np.array([r.tau for r in t]),
            "collided": np.array([r.collided for r in t], dtype=bool),
            "stalled": np.array([r.stalled for r in t], dtype=bool),
        }
        if t and t[0].concentrations is not None:
            out["concentrations"] = np.array([r.concentrations for r in t])
        return out


def _seed_streams(seed: int) -> dict[str, np.random.Generator]:
    """Independent generators for the world, the sensors and the arbiter, from one seed."""
    world_ss, sensor_ss, arbiter_ss = np.random.SeedSequence(seed).spawn(3)
    return {"world": int(world_ss.generate_state(1)[0]),
            "sensors": np.random.default_rng(sensor_ss),
            "arbiter": np.random.default_rng(arbiter_ss)}


def run_episode(world: Any, arbiter: str | Arbiter, paratope: Any, seed: int, *,
                robot: str = "pioneer3dx", idiotope: Any | None = None,
                arbiter_params: Mapping[str, Any] | None = None,
                time_limit: float | None = None, delta: float | None = None,
                world_options: Mapping[str, Any] | None = None,
                components: Mapping[str, Mapping[str, Any]] | None = None,
                p_max: float = 1.0, record_trace: bool = True,
                run_id: str | None = None, registry: Registry | None = None,
                notify: bool = True) -> EpisodeResult:
    """Run one episode of ``arbiter`` driving ``robot`` in ``world``.

    ``world`` is a registered world name, a world file path or a ready Simulation;
    ``arbiter`` a registered name (with ``arbiter_params``) or an instance.
    ``paratope`` is the initial P (N x L, values in [0, 1]); it is copied, never
    modified. ``idiotope`` defaults to Table 3 when the shape is 16 x 8, else zeros.
    ``components`` gives constructor parameters per component name, e.g.
    ``{"laser": {"noise": 0.0}}``. The seed fixes everything random: sensor noise,
    actuation noise and the arbiter's draws.
    """
    reg = registry or get_registry()
    spec: RobotSpec = reg.get("robot", robot)
    components = dict(components or {})
    delta = spec.delta if delta is None else delta
    _check_positive("delta", delta)
    if time_limit is not None:
        _check_positive("time_limit", time_limit)
    seed = _check_seed(seed)

    wopts = dict(world_options or {})
    wopts.setdefault("robot_radius", spec.radius)
    if time_limit is not None:
        wopts["time_limit"] = time_limit
    if isinstance(world, (str, os.PathLike)):
        world_name = os.fspath(world)
        sim = reg.open_world(world_name, **wopts)
    else:
        sim, world_name = world, getattr(world, "name", type(world).__name__)
        if time_limit is not None:
            sim.time_limit = time_limit
    dt = float(sim.dt)
    _check_positive("dt", dt)
    steps = delta / dt
    if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
        raise ArbiterInputError(f"delta: expected a multiple of the world's dt={dt:g} s, got {delta:g}")
    steps = int(round(steps))

    def make(kind: str, name: str) -> Any:
        return reg.create(kind, name, **dict(components.get(name, {})))

    sensors = {name: make("sensor", name) for name in spec.sensors}
    detector = make("detector", spec.detector)
    antibodies = [make("antibody", name) for name in spec.antibodies]
    reinforcer = make("reinforcer", spec.reinforcer)
    if isinstance(arbiter, str):
        arbiter_name = arbiter
        arb = reg.create("arbiter", arbiter, **dict(arbiter_params or {}))
    else:
        arb, arbiter_name = arbiter, getattr(arbiter, "name", type(arbiter).__name__)

    N, L = len(antibodies), len(detector.antigens)
    P0 = as_matrix("paratope", paratope, shape=(N, L), low=0.0, high=p_max)
    if idiotope is None:
        from .network import TABLE3_IDIOTOPE
        idiotope = TABLE3_IDIOTOPE if (N, L) == TABLE3_IDIOTOPE.shape else np.zeros((N, L))
    net = ImmuneNetwork(P0.copy(), idiotope, p_max=p_max)

    streams = _seed_streams(seed)
    sim.reset(seed=streams["world"])
    for s in sensors.values():
        s.reset(streams["sensors"])
    detector.reset()
    reinforcer.reset()
    arb.reset(net, streams["arbiter"])
    rng = streams["arbiter"]

    hooks = reg.plugin_manager.hook if (notify and reg.plugin_manager is not None) else None
    observe = hooks is not None and bool(hooks.arbiter_iteration.get_hookimpls())
    info = EpisodeInfo(world_name, arbiter_name, spec.name, seed, run_id, tuple(spec.antibodies),
                       tuple(detector.antigens))
    if hooks is not None:
        hooks.arbiter_episode_start(episode=info)

    stall_antigens = detector.stall_antigens
    keep_conc = arb.uses_concentrations
    readings = {name: s.read(sim) for name, s in sensors.items()}
    trace: list[IterationRecord] = []
    usage = [0] * N
    iterations = mu = stalls = stall_iters = stall_diffs = collisions = 0
    was_stalled = False
    while not sim.done:
        t0, pose0, doors0, odo0 = sim.time, sim.pose, sim.doors_crossed, sim.odometer
        presentation: Presentation = detector.detect(readings)
        check_presentation(net, presentation)
        selection: Selection = arb.select(net, presentation, rng)
        chosen = selection.chosen
        if not 0 <= chosen < N:
            raise ArbiterInputError(f"arbiter {arbiter_name!r} chose antibody {chosen}, expected 0..{N - 1}")
        antibody = antibodies[chosen]
        antibody.start(readings)
        fresh = dict(readings)
        collided = False
        for k in range(steps):
            if k and antibody.needs:
                for name in antibody.needs:
                    fresh[name] = sensors[name].read(sim)
            v, omega = antibody.command(fresh)
            collided |= bool(sim.step(v, omega))
            if sim.done:
                break
        after = {name: s.read(sim) for name, s in sensors.items()}
        outcome = IterationOutcome(chosen, collided, sim.doors_crossed - doors0,
                                   sim.odometer - odo0, sim.time - t0)
        tau = float(reinforcer.score(readings, after, presentation, outcome))
        reinforce(net, selection, presentation.dominant, tau, p_max=p_max)

        stalled = not stall_antigens.isdisjoint(presentation.presenting)
        if stalled and not was_stalled:
            stalls += 1
        was_stalled = stalled
        iterations += 1
        usage[chosen] += 1
        differs = chosen != selection.alpha
        mu += differs
        if stalled:
            stall_iters += 1
            stall_diffs += differs
        collisions += collided
        if record_trace or observe:
            record = IterationRecord(
                iterations - 1, t0, pose0, tuple(sorted(presentation.presenting)), presentation.dominant,
                selection.alpha, chosen, tau, collided, stalled,
                tuple(net.concentrations.tolist()) if keep_conc else None)
            if record_trace:
                trace.append(record)
            if observe:
                hooks.arbiter_iteration(episode=info, record=record)
        readings = after

    result = EpisodeResult(
        world=world_name, arbiter=arbiter_name, seed=seed,
        T=float(sim.time), stalls=stalls, completed=bool(sim.completed), iterations=iterations,
        mu_count=mu, stall_iterations=stall_iters, stall_differences=stall_diffs,
        collisions=collisions, doors_crossed=int(sim.doors_crossed), antibody_usage=usage,
        final_paratope=net.paratope.copy(), trace=trace)
    if hooks is not None:
        hooks.arbiter_episode_end(episode=info, result=result)
    return result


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
