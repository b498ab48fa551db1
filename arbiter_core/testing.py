"""The conformance kit: checks a plugin author runs over their components.

Each ``check_*`` function drives one component with inputs drawn by hypothesis
and raises :class:`AssertionError` with a message naming the component and the
rule it broke (hypothesis adds the shrunk falsifying example as a note). Call
them from an ordinary pytest test::

    from arbiter_core.testing import check_arbiter, check_sensor, FakeWorld

    def test_my_arbiter():
        check_arbiter(MyArbiter)                 # a class, an instance or a registered name

    def test_my_sensor():
        check_sensor(MySensor, FakeWorld())      # FakeWorld: no simulator needed

The component argument is always one of: a registered name (looked up in
``registry``, default the process-wide registry of :func:`arbiter_core.get_registry`),
a class (instantiated with ``params``) or a ready instance. Robots, sensors and
detectors named by the optional ``robot``/``sensors``/``detector`` arguments are
looked up the same way.

``check_arbiter(arbiter, *, registry=None, params=None, n=None, l=None, max_examples=50)``
    On random networks (P, I, C) and sequences of presentations with an
    :func:`~arbiter_core.reinforce` after each selection: :meth:`Arbiter.select`
    returns a :class:`~arbiter_core.Selection` whose ``alpha`` and ``chosen`` are
    Python ints in ``0..N-1``; ``alpha`` is an argmax of S1
    (:func:`arbiter_core.immune.strength_of_match`); ``select`` leaves the paratope
    and the idiotope as they were; the concentrations stay a finite, non-negative
    vector of length N; after :meth:`Arbiter.reset` with a generator of the same
    seed, the same inputs give the same choices (so ``reset`` must forget all
    per-episode state). ``n``/``l`` pin the network size (default: drawn, N in
    1..16, L in 1..8). An arbiter may refuse a network it cannot work with (say,
    too few antibodies for its alternatives) by raising
    :class:`~arbiter_core.ArbiterInputError` from ``reset``; such examples are
    skipped (all of them refused is a failure). Any other network it must handle.
``check_sensor(sensor, world=None, *, registry=None, params=None, max_examples=30)``
    ``world`` must implement the protocols the sensor ``requires``; the default is
    a :class:`FakeWorld`, which implements every protocol of
    :mod:`arbiter_core.protocols` analytically, and whose robot is then placed at
    random poses. ``read`` returns something (not None), does not move the world,
    and returns the same reading after ``reset`` with a generator of the same seed.
``check_antibody(antibody, robot=None, *, sensors=None, registry=None, params=None, world=None, max_examples=30, steps=5)``
    Readings come from the robot's own sensors (``robot``: a
    :class:`~arbiter_core.RobotSpec` or a registered robot name; or ``sensors``:
    sensor names, classes or instances, or a mapping name -> any of those; default:
    the sensors the antibody ``needs``) read over a :class:`FakeWorld`. ``start``
    accepts them and ``command`` returns two finite real numbers ``(v, omega)``, for
    ``steps`` physics steps with the sensors the antibody ``needs`` re-read between
    them (as the episode loop does). Every name in ``needs`` must be a sensor of
    the robot.
``check_detector(detector, robot=None, *, sensors=None, registry=None, params=None, world=None, max_examples=30, iterations=6)``
    ``antigens`` is a non-empty tuple of names, ``priorities`` has one int per
    antigen, ``stall_antigens`` lie in ``0..L-1``. Over a short drive through the
    FakeWorld (standing still sometimes, so stall antigens can present) ``detect``
    returns a :class:`~arbiter_core.Presentation` of at least one antigen, every
    index in ``0..L-1``, and a dominant antigen of the highest priority among those
    presenting. Readings as for ``check_antibody`` (default: every registered sensor).
``check_reinforcer(reinforcer, robot=None, *, sensors=None, detector=None, registry=None, params=None, world=None, n_antigens=8, n_antibodies=16, max_examples=30)``
    ``reset`` works and ``score(before, after, presentation, outcome)`` returns a
    finite real number, for readings taken before and after a random motion in a
    FakeWorld, presentations from the robot's detector (``detector``, or the
    robot's; otherwise random ones over ``n_antigens`` antigens) and the motion's
    :class:`~arbiter_core.IterationOutcome`. Readings as for ``check_detector``.

``check_antibody``, ``check_detector`` and ``check_reinforcer`` take a ``world`` that
must be a :class:`FakeWorld` (default ``FakeWorld()``; pass your own size or markers);
``delta`` (default 0.5 s) is how long each drawn motion lasts.

Every check also takes ``max_examples`` and ``settings``: hypothesis settings whose
other options apply (e.g. ``settings(phases=[Phase.explicit, Phase.generate])`` to
skip shrinking in a fast CI job). An exception a component raises on valid input is
reported as an AssertionError naming the component and the call.

Strategies (hypothesis; also exported for authors' own properties):
:func:`paratopes`, :func:`idiotopes`, :func:`concentrations`, :func:`networks`,
:func:`presentations`, :func:`scenarios`, :func:`taus`, :func:`poses`.

Helpers that need no hypothesis: :class:`FakeWorld` (a round room, a robot, a few
markers on the wall; a complete :class:`~arbiter_core.protocols.Simulation`) and
:class:`ScriptedReinforcer` (taus from a list or a callable, for tests and examples).
"""
from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .errors import ArbiterInputError
from .immune import reinforce, strength_of_match
from .interfaces import (AntigenDetector, Antibody, Arbiter, IterationOutcome, Readings,
                         Reinforcer, RobotSpec, Sensor)
from .network import ImmuneNetwork, Presentation, Selection
from .protocols import MarkerSighting, WorldMap

try:  # hypothesis is a test dependency; FakeWorld and ScriptedReinforcer work without it
    from hypothesis import HealthCheck, assume, given, settings
    from hypothesis import strategies as st
except ImportError:  # pragma: no cover
    st = None  # type: ignore[assignment]

__all__ = [
    "check_arbiter", "check_sensor", "check_antibody", "check_detector", "check_reinforcer",
    "paratopes", "idiotopes", "concentrations", "networks", "presentations", "scenarios",
    "taus", "poses", "FakeWorld", "ScriptedReinforcer", "same",
]

MAX_N = 16
MAX_L = 8


def _need_hypothesis() -> None:
    if st is None:  # pragma: no cover
        raise ImportError("arbiter_core.testing needs hypothesis: pip install 'idiotypic-arbiter[test]'")


def _settings(max_examples: int, parent=None):
    # ``parent`` (hypothesis settings, e.g. a profile) supplies everything not fixed here
    return settings(parent, max_examples=max_examples, deadline=None, database=None,
                    suppress_health_check=list(HealthCheck), report_multiple_bugs=False)


def _call(label: str, what: str, fn: Callable[..., Any], *args: Any) -> Any:
    """Call a component's method; an exception it raises becomes an AssertionError saying so."""
    try:
        return fn(*args)
    except AssertionError:
        raise
    except Exception as exc:  # noqa: BLE001 - any crash on valid input is a violation
        raise AssertionError(f"{label}: {what} raised {type(exc).__name__}: {exc}") from exc


# ---------------------------------------------------------------------------
# Helpers without hypothesis
# ---------------------------------------------------------------------------

class ScriptedReinforcer(Reinforcer):
    """A reinforcer whose taus are scripted: a list (cycled) or a callable.

    ``taus`` is a sequence of numbers, used in order and cycled when exhausted
    (``cycle=False``: running out is an error), or a callable
    ``taus(index, presentation, outcome) -> float`` where ``index`` counts the
    calls to :meth:`score` since :meth:`reset`. :meth:`next_tau` gives the next
    tau without readings, for loops that have none (see ``examples/embed_minimal.py``).
    """

    name = "scripted"

    def __init__(self, taus: Sequence[float] | Callable[..., float] = (0.0,), *, cycle: bool = True):
        if callable(taus):
            self._fn: Callable[..., float] | None = taus
            self._taus: tuple[float, ...] = ()
        else:
            try:
                values = tuple(float(t) for t in taus)
            except (TypeError, ValueError):
                raise ArbiterInputError(f"taus: expected numbers or a callable, got {taus!r}") from None
            if not values:
                raise ArbiterInputError("taus: expected at least one tau")
            if not all(math.isfinite(t) for t in values):
                raise ArbiterInputError(f"taus: expected finite numbers, got {values}")
            self._fn, self._taus = None, values
        self.cycle = bool(cycle)
        self.index = 0

    def reset(self) -> None:
        """Start the script again."""
        self.index = 0

    def next_tau(self, presentation: Presentation | None = None,
                 outcome: IterationOutcome | None = None) -> float:
        """The next scripted tau (advances the script)."""
        i = self.index
        if self._fn is not None:
            tau = float(self._fn(i, presentation, outcome))
        elif i < len(self._taus) or self.cycle:
            tau = self._taus[i % len(self._taus)]
        else:
            raise ArbiterInputError(f"taus: the script of {len(self._taus)} taus is exhausted")
        self.index = i + 1
        return tau

    def score(self, before: Readings, after: Readings, presentation: Presentation,
              outcome: IterationOutcome) -> float:
        return self.next_tau(presentation, outcome)


class FakeWorld:
    """A round room of radius ``radius`` centred on the origin, with markers on its wall.

    A pure-Python :class:`~arbiter_core.protocols.Simulation` (RangeScanner,
    MarkerCamera, Odometer, CollisionSensor and the stepping part) whose sensing is
    analytic: a ray from inside a circle hits it at a closed-form distance, and no
    point of the wall is ever hidden from an inside point. There are no doors, so
    an episode ends at ``time_limit``. ``markers`` are the polar angles (rad) of
    square markers of side ``marker_size`` centred on the wall. :meth:`set_pose`
    places the robot anywhere its footprint fits.
    """

    name = "fake-round-room"

    def __init__(self, radius: float = 3.0, *, markers: Iterable[float] = (0.0, 2.0 * math.pi / 3),
                 marker_size: float = 0.4, dt: float = 0.1, time_limit: float = 60.0,
                 robot_radius: float = 0.25, start: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        if not radius > robot_radius > 0:
            raise ArbiterInputError(f"radius: expected > robot_radius={robot_radius} > 0, got {radius}")
        self.radius = float(radius)
        self.robot_radius = float(robot_radius)
        self.marker_angles = tuple(float(a) for a in markers)
        self.marker_size = float(marker_size)
        self.dt = float(dt)
        self.time_limit = float(time_limit)
        self.start = tuple(float(s) for s in start)
        self.reset()

    # -- state ----------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        self._x, self._y, self._theta = self.start
        self._time = 0.0
        self._odometer = 0.0
        self._collided = False

    def set_pose(self, x: float, y: float, theta: float) -> None:
        """Put the robot at ``(x, y, theta)``; its footprint must fit in the room."""
        if math.hypot(x, y) + self.robot_radius > self.radius + 1e-12:
            raise ArbiterInputError(f"pose: ({x}, {y}) puts the robot through the wall")
        self._x, self._y, self._theta = float(x), float(y), float(theta)

    @property
    def pose(self) -> tuple[float, float, float]:
        return (self._x, self._y, self._theta)

    @property
    def time(self) -> float:
        return self._time

    @property
    def odometer(self) -> float:
        return self._odometer

    @property
    def collided(self) -> bool:
        return self._collided

    doors_crossed = 0
    n_doors = 0
    completed = False

    @property
    def done(self) -> bool:
        return self._time >= self.time_limit - 1e-9

    def step(self, v: float, omega: float) -> bool:
        """One ``dt`` of a unicycle; a move through the wall does not happen (collision)."""
        v, omega = float(v), float(omega)
        if not (math.isfinite(v) and math.isfinite(omega)):
            raise ArbiterInputError(f"step: expected finite (v, omega), got ({v}, {omega})")
        heading = self._theta + 0.5 * omega * self.dt
        nx = self._x + v * math.cos(heading) * self.dt
        ny = self._y + v * math.sin(heading) * self.dt
        self._time += self.dt
        turned = self._theta + omega * self.dt  # a round robot can always turn on the spot
        self._theta = math.atan2(math.sin(turned), math.cos(turned))
        if math.hypot(nx, ny) + self.robot_radius > self.radius:
            self._collided = True
            return True
        self._odometer += math.hypot(nx - self._x, ny - self._y)
        self._x, self._y = nx, ny
        self._collided = False
        return False

    # -- sensing --------------------------------------------------------------
    def _origin(self, offset: tuple[float, float]) -> tuple[float, float]:
        c, s = math.cos(self._theta), math.sin(self._theta)
        ox, oy = float(offset[0]), float(offset[1])
        return self._x + c * ox - s * oy, self._y + s * ox + c * oy

    def range_scan(self, bearings: np.ndarray, max_range: float, *,
                   offset: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        b = np.asarray(bearings, dtype=float)
        ox, oy = self._origin(offset)
        phi = self._theta + b
        dx, dy = np.cos(phi), np.sin(phi)
        od = ox * dx + oy * dy
        # |o + t d| = R  =>  t = -o.d + sqrt((o.d)^2 - |o|^2 + R^2), positive from inside
        t = -od + np.sqrt(np.maximum(od * od - (ox * ox + oy * oy) + self.radius ** 2, 0.0))
        return np.minimum(t, float(max_range))

    def visible_markers(self, fov: float, max_range: float, *,
                        offset: tuple[float, float] = (0.0, 0.0)) -> list[MarkerSighting]:
        ox, oy = self._origin(offset)
        seen = []
        for k, a in enumerate(self.marker_angles):
            mx, my = self.radius * math.cos(a), self.radius * math.sin(a)
            dist = math.hypot(mx - ox, my - oy)
            if dist > max_range or dist <= 0:
                continue
            bearing = math.atan2(my - oy, mx - ox) - self._theta
            bearing = math.atan2(math.sin(bearing), math.cos(bearing))
            if abs(bearing) > fov / 2:
                continue
            size = 2.0 * math.atan2(self.marker_size / 2, dist)
            seen.append(MarkerSighting(k, bearing, dist, size, size))
        seen.sort(key=lambda m: m.distance)
        return seen

    def world_map(self) -> WorldMap:
        a = np.linspace(0.0, 2 * math.pi, 65)
        pts = np.stack([self.radius * np.cos(a), self.radius * np.sin(a)], axis=1)
        walls = np.stack([pts[:-1], pts[1:]], axis=1)
        return WorldMap(self.name, (-self.radius, -self.radius, self.radius, self.radius), walls,
                        start=self.start, robot_radius=self.robot_radius)


# ---------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------

#: Drawn values below this are snapped to 0: tiny subnormal RL scores and concentrations mean
#: nothing, and they would only find floating-point underflow (tested separately) in every arbiter.
TINY = 1e-12


def _snap(x: float) -> float:
    return 0.0 if x < TINY else x


def _unit_floats(high: float = 1.0):
    # the corners (0, high, repeated values) find ties and zero rows far more often than uniform floats
    return st.one_of(st.sampled_from([0.0, 0.25 * high, 0.5 * high, high]),
                     st.floats(0.0, high, allow_nan=False, allow_infinity=False).map(_snap))


def _size(value: int | None, high: int):
    return st.just(int(value)) if value is not None else st.integers(1, high)


def paratopes(n: int, l: int, *, p_max: float = 1.0):
    """N x L paratopes with values in [0, p_max] (ties and zeros are frequent; values below
    :data:`TINY` are snapped to 0)."""
    _need_hypothesis()
    return st.lists(_unit_floats(p_max), min_size=n * l, max_size=n * l).map(
        lambda v: np.array(v, dtype=float).reshape(n, l))


def idiotopes(n: int, l: int):
    """N x L idiotopes: all zeros, or values in [0, 1] (mostly 0, 0.5 or 1 as in Table 3)."""
    _need_hypothesis()
    cell = st.one_of(st.sampled_from([0.0, 0.0, 0.5, 1.0]), st.floats(0.0, 1.0))
    return st.one_of(st.just(np.zeros((n, l))),
                     st.lists(cell, min_size=n * l, max_size=n * l).map(
                         lambda v: np.array(v, dtype=float).reshape(n, l)))


def concentrations(n: int):
    """Length-N concentration vectors: all ones (the start), or non-negative values up to 10
    (zeros frequent, values below :data:`TINY` snapped to 0)."""
    _need_hypothesis()
    return st.one_of(st.just(np.ones(n)),
                     st.lists(st.one_of(st.just(0.0), st.floats(0.0, 10.0).map(_snap)), min_size=n, max_size=n).map(
                         lambda v: np.array(v, dtype=float)))


def networks(n: int | None = None, l: int | None = None, *, max_n: int = MAX_N, max_l: int = MAX_L):
    """:class:`ImmuneNetwork` values with random P, I and C (N, L drawn unless given)."""
    _need_hypothesis()

    @st.composite
    def build(draw):
        N, L = draw(_size(n, max_n)), draw(_size(l, max_l))
        return ImmuneNetwork(draw(paratopes(N, L)), draw(idiotopes(N, L)), draw(concentrations(N)))
    return build()


def presentations(l: int, priorities: Sequence[int] | None = None):
    """Presentations over ``l`` antigens: a non-empty set presenting and a dominant one.

    With ``priorities`` the dominant antigen is the presenting one of highest
    priority (:meth:`Presentation.by_priority`); without, any presenting antigen.
    """
    _need_hypothesis()
    if priorities is not None and len(priorities) != l:
        raise ArbiterInputError(f"priorities: expected {l} priorities, got {len(priorities)}")

    @st.composite
    def build(draw):
        pres = draw(st.sets(st.integers(0, l - 1), min_size=1, max_size=l))
        if priorities is not None:
            return Presentation.by_priority(pres, priorities)
        return Presentation(pres, draw(st.sampled_from(sorted(pres))))
    return build()


def taus(bound: float = 1.0):
    """RL scores in [-bound, bound], with 0 and the bounds frequent."""
    _need_hypothesis()
    return st.one_of(st.sampled_from([0.0, 0.1, -0.1, bound, -bound]),
                     st.floats(-bound, bound, allow_nan=False))


def scenarios(n: int | None = None, l: int | None = None, *, max_steps: int = 6,
              priorities: Sequence[int] | None = None):
    """``(network, [(presentation, tau), ...], seed)``: what an arbiter meets in a short episode."""
    _need_hypothesis()

    @st.composite
    def build(draw):
        net = draw(networks(n, l))
        L = net.n_antigens
        pri = priorities if priorities is not None and len(priorities) == L else None
        steps = draw(st.lists(st.tuples(presentations(L, pri), taus()), min_size=1, max_size=max_steps))
        return net, steps, draw(st.integers(0, 2 ** 32 - 1))
    return build()


def poses(world: FakeWorld):
    """Poses ``(x, y, theta)`` where the robot's footprint fits in a :class:`FakeWorld`."""
    _need_hypothesis()
    reach = max(world.radius - world.robot_radius - 1e-6, 0.0)
    angle = st.floats(-math.pi, math.pi)
    return st.tuples(st.floats(0.0, 1.0), angle, angle).map(
        lambda t: (reach * math.sqrt(t[0]) * math.cos(t[1]), reach * math.sqrt(t[0]) * math.sin(t[1]), t[2]))


# ---------------------------------------------------------------------------
# Resolving components
# ---------------------------------------------------------------------------

def _registry(registry):
    if registry is not None:
        return registry
    from .registry import get_registry
    return get_registry()


def _resolve(kind: str, target: Any, base: type, registry, params: Mapping[str, Any] | None):
    """(instance, factory or None, label) for a registered name, a class or an instance."""
    params = dict(params or {})
    if isinstance(target, str):
        reg = _registry(registry)
        reg.get(kind, target)  # UnknownComponentError with a did-you-mean
        factory = lambda: reg.create(kind, target, **params)  # noqa: E731
        label = f"{kind} {target!r}"
    elif isinstance(target, type):
        assert issubclass(target, base), f"{target.__name__} is not a subclass of {base.__name__}"
        factory = lambda: target(**params)  # noqa: E731
        label = f"{kind} {getattr(target, 'name', '') or target.__name__!r}"
    else:
        if params:
            raise ArbiterInputError(f"params: given an instance of {type(target).__name__}, params cannot apply")
        factory = None
        label = f"{kind} {getattr(target, 'name', '') or type(target).__name__!r}"
    obj = factory() if factory is not None else target
    assert isinstance(obj, base), f"{label}: {type(obj).__name__} is not a {base.__name__}"
    name = getattr(type(obj), "name", "")
    assert isinstance(name, str) and name, f"{label}: the class-level `name` must be a non-empty string, got {name!r}"
    return obj, factory, label


def _robot(robot, registry) -> RobotSpec | None:
    if robot is None or isinstance(robot, RobotSpec):
        return robot
    return _registry(registry).get("robot", robot)


def _sensors(sensors, robot: RobotSpec | None, fallback: Iterable[str], registry) -> dict[str, Sensor]:
    """Sensor instances by name, from ``sensors``, the robot's sensors, or ``fallback`` names."""
    if sensors is None:
        names = list(robot.sensors) if robot is not None else list(fallback)
        sensors = {n: n for n in names}
    elif not isinstance(sensors, Mapping):
        items = {}
        for s in sensors:
            key = s if isinstance(s, str) else getattr(s, "name", "")
            items[key] = s
        sensors = items
    out: dict[str, Sensor] = {}
    for key, s in sensors.items():
        if isinstance(s, str):
            s = _registry(registry).create("sensor", s)
        elif isinstance(s, type):
            s = s()
        assert isinstance(s, Sensor), f"sensor {key!r}: {type(s).__name__} is not a Sensor"
        out[key] = s
    return out


def _check_world(world, sensors: Mapping[str, Sensor], label: str) -> None:
    for key, s in sensors.items():
        for proto in getattr(type(s), "requires", ()):
            assert isinstance(world, proto), (
                f"{label}: the world {type(world).__name__} does not implement {proto.__name__}, "
                f"which sensor {key!r} requires")


def _read_all(sensors: Mapping[str, Sensor], world) -> dict[str, Any]:
    return {k: _call(f"sensor {k!r}", "read()", s.read, world) for k, s in sensors.items()}


def _reset_sensors(sensors: Mapping[str, Sensor], seed: int) -> None:
    rng = np.random.default_rng(seed)
    for k, s in sensors.items():
        _call(f"sensor {k!r}", "reset()", s.reset, rng)


def _is_int(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _is_real(x: Any) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


def same(a: Any, b: Any) -> bool:
    """Deep equality for readings: arrays, floats (NaN equals NaN), mappings, sequences, dataclasses."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape:
            return False
        if a.dtype.kind in "fc" or b.dtype.kind in "fc":
            return bool(np.array_equal(a, b, equal_nan=True))
        return bool(np.array_equal(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if dataclasses.is_dataclass(a) and not isinstance(a, type) and type(a) is type(b):
        return all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    try:
        return bool(a == b)
    except Exception:  # noqa: BLE001
        return False


def _drive(world, seconds: float, v: float, omega: float) -> tuple[bool, float, float]:
    """Run ``(v, omega)`` for ``seconds``; (collided, distance, duration)."""
    t0, odo0, hit = world.time, world.odometer, False
    for _ in range(max(1, int(round(seconds / world.dt)))):
        hit |= bool(world.step(v, omega))
    return hit, world.odometer - odo0, world.time - t0


# ---------------------------------------------------------------------------
# The checks
# ---------------------------------------------------------------------------

def _check_concentrations(label: str, network: ImmuneNetwork, when: str) -> None:
    C = network.concentrations
    N = network.n_antibodies
    assert isinstance(C, np.ndarray) and C.shape == (N,), (
        f"{label}: {when}, concentrations must be a numpy vector of length N={N}, got "
        f"{type(C).__name__} {getattr(C, 'shape', '')}")
    assert np.all(np.isfinite(C)), f"{label}: {when}, concentrations are not finite: {C}"
    assert np.all(C >= 0), f"{label}: {when}, concentrations are negative: {C}"


def _run_arbiter(arb: Arbiter, label: str, network: ImmuneNetwork,
                 steps: Sequence[tuple[Presentation, float]], seed: int) -> list[tuple[int, int, tuple]]:
    """Reset ``arb`` on ``network`` and run ``steps``, checking each selection; the choices."""
    rng = np.random.default_rng(seed)
    try:
        arb.reset(network, rng)
    except AssertionError:
        raise
    except ArbiterInputError:
        # an arbiter may refuse a network it cannot work with (e.g. too few antibodies for
        # its alternatives), with a clear error at reset: this example does not apply
        assume(False)
    except Exception as exc:  # noqa: BLE001
        raise AssertionError(f"{label}: reset() raised {type(exc).__name__}: {exc}") from exc
    _check_concentrations(label, network, "after reset()")
    N = network.n_antibodies
    out = []
    for k, (pres, tau) in enumerate(steps):
        P_before = network.paratope.copy()
        I_before = network.idiotope.copy()
        S1 = strength_of_match(P_before, pres)
        sel = _call(label, f"select() at step {k} ({pres})", arb.select, network, pres, rng)
        where = f"step {k} ({pres})"
        assert isinstance(sel, Selection), f"{label}: {where}: select returned {type(sel).__name__}, expected a Selection"
        for field in ("alpha", "chosen"):
            value = getattr(sel, field)
            assert _is_int(value), (
                f"{label}: {where}: Selection.{field} must be a Python int, got {type(value).__name__} "
                f"{value!r} (wrap it in int())")
            assert 0 <= value < N, f"{label}: {where}: Selection.{field}={value} is out of range 0..{N - 1}"
        top = float(S1.max())
        assert S1[sel.alpha] >= top - 1e-12 * max(1.0, abs(top)), (
            f"{label}: {where}: alpha={sel.alpha} is not an argmax of S1: S1[alpha]={S1[sel.alpha]!r}, "
            f"max S1={top!r} at {int(np.argmax(S1))}; S1={S1.tolist()}")
        assert network.paratope.shape == P_before.shape and np.array_equal(network.paratope, P_before), (
            f"{label}: {where}: select modified the paratope (only the reinforcer may change P)")
        assert network.idiotope.shape == I_before.shape and np.array_equal(network.idiotope, I_before), (
            f"{label}: {where}: select modified the idiotope")
        _check_concentrations(label, network, f"after select at {where}")
        out.append((sel.alpha, sel.chosen, tuple(network.concentrations.tolist())))
        reinforce(network, sel, pres.dominant, tau)
    return out


def check_arbiter(arbiter: str | type[Arbiter] | Arbiter, *, registry=None,
                  params: Mapping[str, Any] | None = None, n: int | None = None, l: int | None = None,
                  max_examples: int = 50, settings=None) -> None:
    """Check an arbiter's contract (see the module docstring); raise AssertionError on a violation."""
    _need_hypothesis()
    arb, factory, label = _resolve("arbiter", arbiter, Arbiter, registry, params)
    assert isinstance(type(arb).uses_concentrations, bool), f"{label}: uses_concentrations must be a bool"

    @_settings(max_examples, settings)
    @given(scenarios(n, l))
    def prop(scenario):
        net, steps, seed = scenario
        first = _run_arbiter(arb, label, net.copy(), steps, seed)
        again = _run_arbiter(arb, label, net.copy(), steps, seed)
        assert again == first, (
            f"{label}: not deterministic after reset(): the same network, presentations and seed gave "
            f"choices {[(a, c) for a, c, _ in first]} then {[(a, c) for a, c, _ in again]} "
            f"(or different concentrations)")
        if factory is not None:
            fresh = _run_arbiter(factory(), label, net.copy(), steps, seed)
            assert fresh == first, (
                f"{label}: a fresh instance chose {[(a, c) for a, c, _ in fresh]} but a reset one chose "
                f"{[(a, c) for a, c, _ in first]}: reset() does not forget some state")

    prop()


def check_sensor(sensor: str | type[Sensor] | Sensor, world: Any = None, *, registry=None,
                 params: Mapping[str, Any] | None = None, max_examples: int = 30, settings=None) -> None:
    """Check a sensor's contract over ``world`` (default a :class:`FakeWorld`)."""
    _need_hypothesis()
    s, factory, label = _resolve("sensor", sensor, Sensor, registry, params)
    world = FakeWorld() if world is None else world
    requires = getattr(type(s), "requires", ())
    assert isinstance(requires, tuple), f"{label}: `requires` must be a tuple of protocols, got {requires!r}"
    _check_world(world, {s.name: s}, label)
    movable = isinstance(world, FakeWorld)
    pose_strategy = poses(world) if movable else st.just(None)

    @_settings(max_examples, settings)
    @given(pose_strategy, st.integers(0, 2 ** 32 - 1))
    def prop(pose, seed):
        if pose is not None:
            world.set_pose(*pose)
        state = (world.pose, world.time, world.odometer) if movable else None
        _call(label, "reset()", s.reset, np.random.default_rng(seed))
        first = _call(label, "read()", s.read, world)
        assert first is not None, f"{label}: read() returned None"
        if movable:
            assert (world.pose, world.time, world.odometer) == state, f"{label}: read() moved the world"
        s.reset(np.random.default_rng(seed))
        again = _call(label, "read()", s.read, world)
        assert same(first, again), (
            f"{label}: not deterministic: after reset() with the same seed read() gave {first!r} then {again!r}")
        if factory is not None:
            other = factory()
            other.reset(np.random.default_rng(seed))
            fresh = _call(label, "read()", other.read, world)
            assert same(first, fresh), f"{label}: a fresh instance read {fresh!r}, a reset one {first!r}"

    prop()


def check_antibody(antibody: str | type[Antibody] | Antibody, robot: RobotSpec | str | None = None, *,
                   sensors: Any = None, registry=None, params: Mapping[str, Any] | None = None,
                   world: FakeWorld | None = None, max_examples: int = 30, steps: int = 5,
                   settings=None) -> None:
    """Check an antibody's contract with readings from the robot's sensors over a FakeWorld."""
    _need_hypothesis()
    ab, _factory, label = _resolve("antibody", antibody, Antibody, registry, params)
    needs = getattr(type(ab), "needs", ())
    assert isinstance(needs, tuple) and all(isinstance(x, str) for x in needs), (
        f"{label}: `needs` must be a tuple of sensor names, got {needs!r}")
    spec = _robot(robot, registry)
    sens = _sensors(sensors, spec, needs, registry)
    missing = [x for x in needs if x not in sens]
    assert not missing, f"{label}: needs sensors {missing} that the robot does not have (it has {sorted(sens)})"
    world = FakeWorld() if world is None else world
    _check_world(world, sens, label)

    @_settings(max_examples, settings)
    @given(poses(world), st.integers(0, 2 ** 32 - 1))
    def prop(pose, seed):
        world.reset()
        world.set_pose(*pose)
        _reset_sensors(sens, seed)
        readings = _read_all(sens, world)
        _call(label, "start()", ab.start, readings)
        fresh = dict(readings)
        for k in range(steps):
            if k:
                for x in needs:
                    fresh[x] = sens[x].read(world)
            out = _call(label, f"command() at step {k}", ab.command, fresh)
            assert isinstance(out, (tuple, list)) and len(out) == 2, (
                f"{label}: command() must return (v, omega), got {out!r}")
            v, omega = out
            assert _is_real(v) and _is_real(omega), f"{label}: command() must return two real numbers, got {out!r}"
            assert math.isfinite(v) and math.isfinite(omega), f"{label}: command() returned a non-finite {out!r}"
            world.step(float(v), float(omega))

    prop()


def check_detector(detector: str | type[AntigenDetector] | AntigenDetector,
                   robot: RobotSpec | str | None = None, *, sensors: Any = None, registry=None,
                   params: Mapping[str, Any] | None = None, world: FakeWorld | None = None,
                   max_examples: int = 30, iterations: int = 6, delta: float = 0.5,
                   settings=None) -> None:
    """Check an antigen detector's contract on readings taken while driving through a FakeWorld."""
    _need_hypothesis()
    det, _factory, label = _resolve("detector", detector, AntigenDetector, registry, params)
    cls = type(det)
    antigens, priorities, stall = cls.antigens, cls.priorities, cls.stall_antigens
    assert isinstance(antigens, tuple) and antigens and all(isinstance(a, str) for a in antigens), (
        f"{label}: `antigens` must be a non-empty tuple of names, got {antigens!r}")
    L = len(antigens)
    assert isinstance(priorities, tuple) and len(priorities) == L, (
        f"{label}: `priorities` must be a tuple with one priority per antigen ({L}), got {priorities!r}")
    assert all(_is_int(p) for p in priorities), f"{label}: priorities must be ints, got {priorities!r}"
    assert all(_is_int(j) and 0 <= j < L for j in stall), (
        f"{label}: stall_antigens {sorted(stall)} must be antigen indices in 0..{L - 1}")
    spec = _robot(robot, registry)
    fallback = _registry(registry).names("sensor") if sensors is None and spec is None else ()
    sens = _sensors(sensors, spec, fallback, registry)
    world = FakeWorld() if world is None else world
    _check_world(world, sens, label)
    motion = st.one_of(st.just((0.0, 0.0)), st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)))

    @_settings(max_examples, settings)
    @given(poses(world), st.integers(0, 2 ** 32 - 1), st.lists(motion, min_size=iterations, max_size=iterations))
    def prop(pose, seed, motions):
        world.reset()
        world.set_pose(*pose)
        _reset_sensors(sens, seed)
        _call(label, "reset()", det.reset)
        for k, (v, omega) in enumerate(motions):
            pres = _call(label, f"detect() at iteration {k}", det.detect, _read_all(sens, world))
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


def check_reinforcer(reinforcer: str | type[Reinforcer] | Reinforcer, robot: RobotSpec | str | None = None, *,
                     sensors: Any = None, detector: Any = None, registry=None,
                     params: Mapping[str, Any] | None = None, world: FakeWorld | None = None,
                     n_antigens: int = MAX_L, n_antibodies: int = MAX_N, max_examples: int = 30,
                     delta: float = 0.5, settings=None) -> None:
    """Check a reinforcer's contract on readings before and after random motions in a FakeWorld."""
    _need_hypothesis()
    rf, _factory, label = _resolve("reinforcer", reinforcer, Reinforcer, registry, params)
    spec = _robot(robot, registry)
    if detector is None and spec is not None:
        detector = spec.detector
    det = _resolve("detector", detector, AntigenDetector, registry, None)[0] if detector is not None else None
    fallback = _registry(registry).names("sensor") if sensors is None and spec is None else ()
    sens = _sensors(sensors, spec, fallback, registry)
    world = FakeWorld() if world is None else world
    _check_world(world, sens, label)
    if spec is not None:
        n_antibodies = len(spec.antibodies)
    L = len(type(det).antigens) if det is not None else n_antigens
    motion = st.one_of(st.just((0.0, 0.0)), st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)))

    @_settings(max_examples, settings)
    @given(poses(world), st.integers(0, 2 ** 32 - 1), st.lists(st.tuples(motion, presentations(L),
           st.integers(0, n_antibodies - 1), st.sampled_from([0, 0, 1])), min_size=1, max_size=4))
    def prop(pose, seed, script):
        world.reset()
        world.set_pose(*pose)
        _reset_sensors(sens, seed)
        _call(label, "reset()", rf.reset)
        if det is not None:
            det.reset()
        before = _read_all(sens, world)
        for (v, omega), drawn, chosen, doors in script:
            pres = det.detect(before) if det is not None else drawn
            hit, dist, dur = _drive(world, delta, v, omega)
            after = _read_all(sens, world)
            outcome = IterationOutcome(chosen, hit, doors, dist, dur)
            tau = _call(label, f"score() for {pres}, {outcome}", rf.score, before, after, pres, outcome)
            assert _is_real(tau), f"{label}: score() must return a real number, got {type(tau).__name__} {tau!r}"
            assert math.isfinite(tau), f"{label}: score() returned a non-finite tau {tau!r} for {pres}, {outcome}"
            before = after

    prop()
