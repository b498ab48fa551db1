"""One recorded run as a scene to draw: its trace, its world and what its sensors saw.

:func:`load_run` finds a run of an output directory by id (exact, unique prefix or
unique substring) and returns a :class:`RunScene`: the record, the compact trace
(``traces/*.npz``, see :func:`arbiter_core.experiments.output.compact_trace`), the world's
:class:`~arbiter_core.protocols.WorldMap` (opened through the registry, as the
report's trajectory plots do) and the robot's laser and camera geometry.

What the trace does not hold is rebuilt from the world geometry:

* door states: the protocol's door rule (crossing a door's line closes it behind the
  robot once its disc has left the line) applied to the traced path,
  :func:`door_close_iterations`;
* laser rays and the camera's field: rays cast from the traced pose against the
  walls, obstacles and closed doors, :func:`cast_rays`;
* the markers in view: open doors' markers within the camera's field of view and
  range and in line of sight, :func:`markers_in_view`.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments.components import experiment_registry
from arbiter_core.experiments.output import run_config
from arbiter_core.protocols import MarkerCamera, RangeScanner, WorldMap
from arbiter_core.results.reader import find_run, load_output

#: Used when the robot has no laser-like sensor (a RangeScanner sensor with fov/max_range).
DEFAULT_LASER = {"fov": 180.0, "max_range": 8.0, "offset": (0.0, 0.0)}
#: Used when the robot has no camera-like sensor (a MarkerCamera sensor with fov/max_range).
DEFAULT_CAMERA = {"fov": 60.0, "max_range": 8.0, "offset": (0.0, 0.0)}


@dataclass(frozen=True)
class SensorField:
    """Where a sensor looks from and how far: ``fov`` (deg), ``max_range`` (m) and its
    ``offset`` (x, y) in the robot frame (m)."""

    fov: float
    max_range: float
    offset: tuple[float, float]


@dataclass
class RunScene:
    """A recorded run and everything needed to draw it."""

    record: dict[str, Any]
    trace: dict[str, np.ndarray]
    world_map: WorldMap
    laser: SensorField
    camera: SensorField
    antibodies: list[str]
    antigens: list[str]
    delta: float
    door_closed_at: np.ndarray     # per door: first iteration index at which it is closed (n: never)

    @property
    def n(self) -> int:
        """Number of traced iterations."""
        return len(self.trace["time"])

    @property
    def end_time(self) -> float:
        """The run's task time T (s): when the last door was crossed, or the time limit."""
        return float(self.record.get("T", self.trace["time"][-1] + self.delta if self.n else 0.0))

    def antibody_name(self, i: int) -> str:
        return self.antibodies[i] if 0 <= i < len(self.antibodies) else str(i)

    def antigen_name(self, i: int) -> str:
        return self.antigens[i] if 0 <= i < len(self.antigens) else str(i)

    def segments_at(self, i: int) -> np.ndarray:
        """Every solid segment at iteration ``i`` (walls, obstacle edges, closed doors), S x 2 x 2."""
        closed = [d.line for d, at in zip(self.world_map.doors, self.door_closed_at) if at <= i]
        if not closed:
            return self._static
        return np.concatenate([self._static, np.asarray(closed, dtype=float).reshape(-1, 2, 2)])

    def __post_init__(self) -> None:
        self._static = static_segments(self.world_map)


# -- finding a run --------------------------------------------------------------------------

def load_run(out_dir: str | os.PathLike, query: str, *, registry: Any | None = None) -> RunScene:
    """The :class:`RunScene` of the run ``query`` (see :func:`find_run`) of ``out_dir``."""
    out = Path(out_dir)
    meta, records = load_output(out)
    rec = dict(find_run(records, query, f"{out / 'runs.jsonl'}: "))
    name = rec.get("trace")
    if not name:
        raise ArbiterInputError(f"{out}: run {rec['run_id']} has no trace (the experiment ran with report.traces: false)")
    try:
        with np.load(out / name) as z:
            trace = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise ArbiterInputError(f"{out / name}: cannot read the trace of run {rec['run_id']}: {exc}") from None
    config = run_config(meta, rec)
    reg = registry or _registry(config)
    stage = next((s for s in config.get("stages", []) if s.get("name") == rec.get("stage")), {})
    robot = config.get("robot", "pioneer3dx")
    spec = reg.get("robot", robot)
    options = {"robot_radius": spec.radius, **dict(stage.get("world_options") or {})}
    sim = reg.open_world(rec["world"], **options)
    if not callable(getattr(sim, "world_map", None)):
        raise ArbiterInputError(f"world {rec['world']!r} gives no world_map(); a replay needs its geometry")
    world_map = sim.world_map()
    laser, camera = sensor_fields(reg, spec, config.get("components") or {})
    delta = float(config.get("delta") or spec.delta)
    x, y = trace["x"].astype(float), trace["y"].astype(float)
    closed = door_close_iterations(x, y, world_map, int(rec.get("doors_crossed", 0)))
    return RunScene(rec, trace, world_map, laser, camera, list(meta.get("antibodies") or []),
                    list(meta.get("antigens") or []), delta, closed)


def _registry(config: Mapping[str, Any]) -> Any:
    return experiment_registry(config.get("plugins") or ())


def sensor_fields(registry: Any, spec: Any, components: Mapping[str, Mapping[str, Any]]) -> tuple[SensorField, SensorField]:
    """The laser's and the camera's :class:`SensorField`: the first sensor of the robot that
    needs a RangeScanner (a MarkerCamera) and has ``fov`` and ``max_range``, built with the
    experiment's component parameters; the defaults above where there is none."""
    found: dict[type, SensorField] = {}
    for name in spec.sensors:
        cls = registry.get("sensor", name)
        for proto in (RangeScanner, MarkerCamera):
            if proto in found or proto not in getattr(cls, "requires", ()):
                continue
            sensor = registry.create("sensor", name, **dict(components.get(name) or {}))
            fov, rng = getattr(sensor, "fov", None), getattr(sensor, "max_range", None)
            if isinstance(fov, (int, float)) and isinstance(rng, (int, float)):
                off = tuple(float(v) for v in getattr(sensor, "offset", (0.0, 0.0)))[:2]
                found[proto] = SensorField(float(fov), float(rng), off)  # type: ignore[arg-type]
    return (found.get(RangeScanner) or SensorField(**DEFAULT_LASER),
            found.get(MarkerCamera) or SensorField(**DEFAULT_CAMERA))


# -- per-iteration series -------------------------------------------------------------------

def stall_starts(stalled: np.ndarray) -> np.ndarray:
    """Where each stall begins: stalled at an iteration and not at the one before."""
    s = np.asarray(stalled, dtype=bool)
    return s & ~np.concatenate([[False], s[:-1]])


def normalized_concentrations(concentrations: np.ndarray) -> np.ndarray:
    """Each iteration's concentrations (Eq. 13) over their sum (iterations x antibodies);
    a row summing to 0 stays 0."""
    C = np.asarray(concentrations, dtype=float)
    return C / np.maximum(C.sum(axis=1, keepdims=True), 1e-12)


# -- geometry -------------------------------------------------------------------------------

def static_segments(world_map: WorldMap) -> np.ndarray:
    """The walls and every obstacle polygon's edges, S x 2 x 2."""
    parts = [np.asarray(world_map.walls, dtype=float).reshape(-1, 2, 2)]
    for poly in world_map.obstacles:
        p = np.asarray(poly, dtype=float)
        parts.append(np.stack([p, np.roll(p, -1, axis=0)], axis=1))
    return np.concatenate(parts)


def cast_rays(segments: np.ndarray, origin: tuple[float, float], angles: np.ndarray,
              max_range: float) -> np.ndarray:
    """Distance along each world-frame angle from ``origin`` to the nearest segment,
    ``max_range`` where none is nearer."""
    ang = np.asarray(angles, dtype=float).ravel()
    if not len(segments):
        return np.full(ang.shape, float(max_range))
    d = np.stack([np.cos(ang), np.sin(ang)], axis=1)[:, None, :]          # R x 1 x 2
    p, e = segments[None, :, 0, :], (segments[:, 1, :] - segments[:, 0, :])[None]
    w = p - np.asarray(origin, dtype=float)                                # 1 x S x 2
    denom = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]                  # R x S
    ok = np.abs(denom) > 1e-12                                             # not parallel
    denom = np.where(ok, denom, 1.0)
    t = (w[..., 0] * e[..., 1] - w[..., 1] * e[..., 0]) / denom
    s = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / denom
    hit = ok & (t >= 0) & (s >= 0) & (s <= 1)
    return np.minimum(np.where(hit, t, np.inf).min(axis=1), float(max_range))


def sensor_origin(pose: tuple[float, float, float], offset: tuple[float, float]) -> tuple[float, float]:
    """A robot-frame ``offset`` in world coordinates at ``pose``."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    return x + c * offset[0] - s * offset[1], y + s * offset[0] + c * offset[1]


def markers_in_view(scene: RunScene, i: int) -> list[int]:
    """Doors whose markers the camera sees at iteration ``i``: door open, marker centre
    within the field of view and range, and no segment in between; nearest first."""
    pose = (float(scene.trace["x"][i]), float(scene.trace["y"][i]), float(scene.trace["theta"][i]))
    ox, oy = sensor_origin(pose, scene.camera.offset)
    half = math.radians(scene.camera.fov) / 2
    segs = scene.segments_at(i)
    seen = []
    for k, door in enumerate(scene.world_map.doors):
        if scene.door_closed_at[k] <= i:
            continue
        cx, cy = np.asarray(door.marker, dtype=float).mean(axis=0)
        dist = math.hypot(cx - ox, cy - oy)
        bearing = (math.atan2(cy - oy, cx - ox) - pose[2] + math.pi) % (2 * math.pi) - math.pi
        if dist > scene.camera.max_range or dist < 1e-9 or abs(bearing) > half:
            continue
        if cast_rays(segs, (ox, oy), np.array([math.atan2(cy - oy, cx - ox)]), dist)[0] < dist - 1e-6:
            continue
        seen.append((dist, k))
    return [k for _, k in sorted(seen)]


def _crosses(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether each move p[k] -> q[k] crosses the segment a-b (strictly)."""
    def side(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])
    s1, s2 = side(a, b, p), side(a, b, q)
    s3, s4 = side(p, q, a), side(p, q, b)
    return (s1 * s2 < 0) & (s3 * s4 < 0)


def _dist_to_segment(pts: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    e = b - a
    t = np.clip(((pts - a) @ e) / max(float(e @ e), 1e-18), 0.0, 1.0)
    return np.hypot(*(pts - (a + t[:, None] * e)).T)


def door_close_iterations(x: np.ndarray, y: np.ndarray, world_map: WorldMap, crossed: int | None = None) -> np.ndarray:
    """Per door, the first iteration at whose start it is closed (``len(x)`` if never).

    The Simulation protocol's door rule on the traced path: a move across an open door's
    line puts it in transit (a move back cancels it); a door in transit closes once the
    robot's centre is a radius away from the line. Poses are traced once per iteration,
    so a door closes here at the first traced pose past it. The last crossing of a run
    happens after its last traced pose: where ``crossed`` (the run's doors_crossed) is
    more than the doors closed on the path, the missing ones close at the last
    iteration, doors in transit first, then the open doors nearest the last pose.
    """
    n = len(x)
    pts = np.stack([np.asarray(x, float), np.asarray(y, float)], axis=1)
    r = float(world_map.robot_radius)
    out = np.full(len(world_map.doors), n, dtype=np.int64)
    in_transit: set[int] = set()
    for k, door in enumerate(world_map.doors):
        a, b = np.asarray(door.line, dtype=float)
        cross = _crosses(pts[:-1], pts[1:], a, b) if n > 1 else np.zeros(0, bool)
        far = _dist_to_segment(pts, a, b) >= r if n else np.zeros(0, bool)
        transit = False
        for j in range(1, n):
            if cross[j - 1]:
                transit = not transit
            if transit and far[j]:
                out[k] = j
                break
        else:
            if transit:
                in_transit.add(k)
    missing = 0 if crossed is None or not n else int(crossed) - int((out < n).sum())
    if missing > 0:
        def nearness(k: int) -> tuple[bool, float]:
            a, b = np.asarray(world_map.doors[k].line, dtype=float)
            return (k not in in_transit, float(_dist_to_segment(pts[-1:], a, b)[0]))
        for k in sorted((k for k in range(len(out)) if out[k] >= n), key=nearness)[:missing]:
            out[k] = n - 1
    return out
