"""check_sensor, check_antibody, check_detector, check_reinforcer: a robot's components over a FakeWorld."""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..interfaces import AntigenDetector, Antibody, IterationOutcome, Reinforcer, RobotSpec, Sensor
from ..network import Presentation
from .support import call_checked, check_world, read_all, registry_or_default, reset_sensors, resolve_component, robot_spec, make_sensors
from .hypothesis_support import need_hypothesis, check_settings, given, st
from .fakeworld import FakeWorld
from .strategies import MAX_L, MAX_N, poses, presentations
from ..validation import is_number
from .values import is_int, same


def _drive(world, seconds: float, v: float, omega: float) -> tuple[bool, float, float]:
    """Run ``(v, omega)`` for ``seconds``; (collided, distance, duration)."""
    t0, odo0, hit = world.time, world.odometer, False
    for _ in range(max(1, int(round(seconds / world.dt)))):
        hit |= bool(world.step(v, omega))
    return hit, world.odometer - odo0, world.time - t0


def check_sensor(sensor: str | type[Sensor] | Sensor, world: Any = None, *, registry=None,
                 params: Mapping[str, Any] | None = None, max_examples: int = 30, settings=None) -> None:
    """Check a sensor's contract over ``world`` (default a :class:`FakeWorld`)."""
    need_hypothesis()
    s, factory, label = resolve_component("sensor", sensor, Sensor, registry, params)
    world = FakeWorld() if world is None else world
    requires = getattr(type(s), "requires", ())
    assert isinstance(requires, tuple), f"{label}: `requires` must be a tuple of protocols, got {requires!r}"
    check_world(world, {s.name: s}, label)
    movable = isinstance(world, FakeWorld)
    pose_strategy = poses(world) if movable else st.just(None)

    @check_settings(max_examples, settings)
    @given(pose_strategy, st.integers(0, 2 ** 32 - 1))
    def prop(pose, seed):
        if pose is not None:
            world.set_pose(*pose)
        state = (world.pose, world.time, world.odometer) if movable else None
        call_checked(label, "reset()", s.reset, np.random.default_rng(seed))
        first = call_checked(label, "read()", s.read, world)
        assert first is not None, f"{label}: read() returned None"
        if movable:
            assert (world.pose, world.time, world.odometer) == state, f"{label}: read() moved the world"
        s.reset(np.random.default_rng(seed))
        again = call_checked(label, "read()", s.read, world)
        assert same(first, again), (
            f"{label}: not deterministic: after reset() with the same seed read() gave {first!r} then {again!r}")
        if factory is not None:
            other = factory()
            other.reset(np.random.default_rng(seed))
            fresh = call_checked(label, "read()", other.read, world)
            assert same(first, fresh), f"{label}: a fresh instance read {fresh!r}, a reset one {first!r}"

    prop()


def check_antibody(antibody: str | type[Antibody] | Antibody, robot: RobotSpec | str | None = None, *,
                   sensors: Any = None, registry=None, params: Mapping[str, Any] | None = None,
                   world: FakeWorld | None = None, max_examples: int = 30, steps: int = 5,
                   settings=None) -> None:
    """Check an antibody's contract with readings from the robot's sensors over a FakeWorld."""
    need_hypothesis()
    ab, _factory, label = resolve_component("antibody", antibody, Antibody, registry, params)
    needs = getattr(type(ab), "needs", ())
    assert isinstance(needs, tuple) and all(isinstance(x, str) for x in needs), (
        f"{label}: `needs` must be a tuple of sensor names, got {needs!r}")
    spec = robot_spec(robot, registry)
    sens = make_sensors(sensors, spec, needs, registry)
    missing = [x for x in needs if x not in sens]
    assert not missing, f"{label}: needs sensors {missing} that the robot does not have (it has {sorted(sens)})"
    world = FakeWorld() if world is None else world
    check_world(world, sens, label)

    @check_settings(max_examples, settings)
    @given(poses(world), st.integers(0, 2 ** 32 - 1))
    def prop(pose, seed):
        world.reset()
        world.set_pose(*pose)
        reset_sensors(sens, seed)
        readings = read_all(sens, world)
        call_checked(label, "start()", ab.start, readings)
        fresh = dict(readings)
        for k in range(steps):
            if k:
                for x in needs:
                    fresh[x] = sens[x].read(world)
            out = call_checked(label, f"command() at step {k}", ab.command, fresh)
            assert isinstance(out, (tuple, list)) and len(out) == 2, (
                f"{label}: command() must return (v, omega), got {out!r}")
            v, omega = out
            assert is_number(v) and is_number(omega), f"{label}: command() must return two real numbers, got {out!r}"
            assert math.isfinite(v) and math.isfinite(omega), f"{label}: command() returned a non-finite {out!r}"
            world.step(float(v), float(omega))

    prop()


def check_detector(detector: str | type[AntigenDetector] | AntigenDetector,
                   robot: RobotSpec | str | None = None, *, sensors: Any = None, registry=None,
                   params: Mapping[str, Any] | None = None, world: FakeWorld | None = None,
                   max_examples: int = 30, iterations: int = 6, delta: float = 0.5,
                   settings=None) -> None:
    """Check an antigen detector's contract on readings taken while driving through a FakeWorld."""
    need_hypothesis()
    det, factory, label = resolve_component("detector", detector, AntigenDetector, registry, params)
    cls = type(det)
    antigens, priorities, stall = cls.antigens, cls.priorities, cls.stall_antigens
    assert isinstance(antigens, tuple) and antigens and all(isinstance(a, str) for a in antigens), (
        f"{label}: `antigens` must be a non-empty tuple of names, got {antigens!r}")
    L = len(antigens)
    assert isinstance(priorities, tuple) and len(priorities) == L, (
        f"{label}: `priorities` must be a tuple with one priority per antigen ({L}), got {priorities!r}")
    assert all(is_int(p) for p in priorities), f"{label}: priorities must be ints, got {priorities!r}"
    assert all(is_int(j) and 0 <= j < L for j in stall), (
        f"{label}: stall_antigens {sorted(stall)} must be antigen indices in 0..{L - 1}")
    spec = robot_spec(robot, registry)
    fallback = registry_or_default(registry).names("sensor") if sensors is None and spec is None else ()
    sens = make_sensors(sensors, spec, fallback, registry)
    world = FakeWorld() if world is None else world
    check_world(world, sens, label)
    motion = st.one_of(st.just((0.0, 0.0)), st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)))

    without = absent_detectors(spec, factory, antigens, label)

    @check_settings(max_examples, settings)
    @given(poses(world), st.integers(0, 2 ** 32 - 1), st.lists(motion, min_size=iterations, max_size=iterations))
    def prop(pose, seed, motions):
        world.reset()
        world.set_pose(*pose)
        reset_sensors(sens, seed)
        call_checked(label, "reset()", det.reset)
        for other, *_ in without:
            other.reset()
        for k, (v, omega) in enumerate(motions):
            readings = read_all(sens, world)
            check_absent(without, readings, label, k)
            pres = call_checked(label, f"detect() at iteration {k}", det.detect, readings)
            where = f"iteration {k}"
            assert isinstance(pres, Presentation), (
                f"{label}: {where}: detect() returned {type(pres).__name__}, expected a Presentation")
            assert pres.presenting, f"{label}: {where}: no antigen presents (at least one must)"
            bad = sorted(j for j in pres.presenting if not 0 <= j < L)
            assert not bad, f"{label}: {where}: antigen indices {bad} out of range 0..{L - 1}"
            top = max(priorities[j] for j in pres.presenting)
            assert pres.dominant in pres.presenting and priorities[pres.dominant] == top, (
                f"{label}: {where}: dominant antigen {pres.dominant} (priority {priorities[pres.dominant]}) is not "
                f"of the highest priority ({top}) among those presenting {sorted(pres.presenting)}")
            _drive(world, delta, v, omega)

    prop()


def absent_detectors(spec: RobotSpec | None, factory: Any, antigens: tuple[str, ...],
                     label: str) -> list[tuple[AntigenDetector, str, set[int]]]:
    """(a fresh detector, an optional sensor of the robot, the antigens that need it) for
    each sensor the robot can run without (none for a ready instance without a factory)."""
    if spec is None or factory is None:
        return []
    out = []
    for sensor, names in spec.optional.items():
        unknown = [n for n in names if n not in antigens]
        assert not unknown, f"{label}: robot {spec.name!r} lists antigens {unknown} for {sensor!r}; its antigens: {antigens}"
        out.append((factory(), sensor, {antigens.index(n) for n in names}))
    return out


def check_absent(without: list, readings: Mapping[str, Any], label: str, k: int) -> None:
    """Each detector of :func:`absent_detectors` on the readings without its sensor: it
    works, and the antigens that need the sensor do not present."""
    for other, sensor, needs in without:
        rest = {n: r for n, r in readings.items() if n != sensor}
        pres = call_checked(label, f"detect() without sensor {sensor!r} at iteration {k}", other.detect, rest)
        shown = sorted(needs & set(pres.presenting))
        assert not shown, (f"{label}: iteration {k}: without sensor {sensor!r} antigens {shown} present, "
                           "which the robot says need it")


def check_reinforcer(reinforcer: str | type[Reinforcer] | Reinforcer, robot: RobotSpec | str | None = None, *,
                     sensors: Any = None, detector: Any = None, registry=None,
                     params: Mapping[str, Any] | None = None, world: FakeWorld | None = None,
                     n_antigens: int = MAX_L, n_antibodies: int = MAX_N, max_examples: int = 30,
                     delta: float = 0.5, settings=None) -> None:
    """Check a reinforcer's contract on readings before and after random motions in a FakeWorld."""
    need_hypothesis()
    rf, _factory, label = resolve_component("reinforcer", reinforcer, Reinforcer, registry, params)
    spec = robot_spec(robot, registry)
    if detector is None and spec is not None:
        detector = spec.detector
    det = resolve_component("detector", detector, AntigenDetector, registry, None)[0] if detector is not None else None
    fallback = registry_or_default(registry).names("sensor") if sensors is None and spec is None else ()
    sens = make_sensors(sensors, spec, fallback, registry)
    world = FakeWorld() if world is None else world
    check_world(world, sens, label)
    if spec is not None:
        n_antibodies = len(spec.antibodies)
    L = len(type(det).antigens) if det is not None else n_antigens
    motion = st.one_of(st.just((0.0, 0.0)), st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)))

    @check_settings(max_examples, settings)
    @given(poses(world), st.integers(0, 2 ** 32 - 1), st.lists(st.tuples(motion, presentations(L),
           st.integers(0, n_antibodies - 1), st.sampled_from([0, 0, 1])), min_size=1, max_size=4))
    def prop(pose, seed, script):
        world.reset()
        world.set_pose(*pose)
        reset_sensors(sens, seed)
        call_checked(label, "reset()", rf.reset)
        if det is not None:
            det.reset()
        before = read_all(sens, world)
        for (v, omega), drawn, chosen, doors in script:
            pres = det.detect(before) if det is not None else drawn
            hit, dist, dur = _drive(world, delta, v, omega)
            after = read_all(sens, world)
            outcome = IterationOutcome(chosen, hit, doors, dist, dur)
            tau = call_checked(label, f"score() for {pres}, {outcome}", rf.score, before, after, pres, outcome)
            assert is_number(tau), f"{label}: score() must return a real number, got {type(tau).__name__} {tau!r}"
            assert math.isfinite(tau), f"{label}: score() returned a non-finite tau {tau!r} for {pres}, {outcome}"
            before = after

    prop()
