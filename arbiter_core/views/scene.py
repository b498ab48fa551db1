"""One recorded run as a scene to draw: its trace, its world and what its sensors saw.

:func:`load_run` finds a run of an output directory by id (exact, unique prefix or
unique substring) and returns a :class:`RunScene`: the record, the compact trace
(``traces/*.npz``, see :func:`arbiter_core.experiments.output.compact_trace`), the opened world (a
Simulation, through the registry, as the report's trajectory plots do), its
:class:`~arbiter_core.protocols.WorldMap` and the robot's laser and camera geometry.

Everything drawn comes from the simulator's own state, never from a second model of it:

* door states: the closed doors the trace records at each iteration's start
  (``doors_closed``, from a world offering :class:`~arbiter_core.protocols.DoorStates`),
  and at the end state (``end_doors_closed``);
* the states: one per traced iteration, then the run's end state (its final pose and
  doors at time T) where the trace has it;
* laser rays and the markers in view: the opened world's own ``range_scan`` and
  ``visible_markers``, with the robot placed at the traced pose and doors
  (:class:`~arbiter_core.protocols.Placement`); none for a world that cannot be placed.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments.components import experiment_registry
from arbiter_core.experiments.output import run_config
from arbiter_core.protocols import MarkerCamera, Placement, RangeScanner, WorldMap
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
    """A recorded run and everything needed to draw it.

    Its *states* are indexed 0..n-1 (the traced iterations, each at its start) and, where
    the trace has the end state, n (the run's end: its final pose and doors at T)."""

    record: dict[str, Any]
    trace: dict[str, np.ndarray]
    world_map: WorldMap
    laser: SensorField
    camera: SensorField
    antibodies: list[str]
    antigens: list[str]
    delta: float
    door_closed_at: np.ndarray     # per door: the first state at which it is closed (``states``: never)
    sim: Any = None                # the opened world, placed at a state to read its sensors
    robot: str = ""                # the experiment's robot, its component parameters and registry
    components: dict[str, Any] = field(default_factory=dict)
    registry: Any = None

    @property
    def n(self) -> int:
        """Number of traced iterations."""
        return len(self.trace["time"])

    @property
    def has_end(self) -> bool:
        """Whether the trace holds the run's end state (state n)."""
        return "end_pose" in self.trace

    @property
    def states(self) -> int:
        """Number of states: the traced iterations, and the end state where recorded."""
        return self.n + int(self.has_end)

    @property
    def end_time(self) -> float:
        """The run's task time T (s): when the last door was crossed, or the time limit."""
        return float(self.record.get("T", self.trace["time"][-1] + self.delta if self.n else 0.0))

    def antibody_name(self, i: int) -> str:
        return self.antibodies[i] if 0 <= i < len(self.antibodies) else str(i)

    def antigen_name(self, i: int) -> str:
        return self.antigens[i] if 0 <= i < len(self.antigens) else str(i)

    def pose_at(self, i: int) -> tuple[float, float, float]:
        """The robot's pose at state ``i``."""
        if i >= self.n:
            return tuple(float(v) for v in self.trace["end_pose"])  # type: ignore[return-value]
        return float(self.trace["x"][i]), float(self.trace["y"][i]), float(self.trace["theta"][i])

    def time_at(self, i: int) -> float:
        """The simulated time of state ``i`` (s)."""
        return self.end_time if i >= self.n else float(self.trace["time"][i])

    def doors_at(self, i: int) -> np.ndarray:
        """Which doors are closed at state ``i`` (bool per door)."""
        return self.door_closed_at <= i

    def placed(self, i: int) -> Any:
        """The opened world with the robot at state ``i``'s pose and doors; None when
        the world cannot be placed (:class:`~arbiter_core.protocols.Placement`)."""
        if not isinstance(self.sim, Placement):
            return None
        self.sim.place(self.pose_at(i), self.doors_at(i).tolist())
        return self.sim

    def laser_ranges(self, i: int, bearings: np.ndarray) -> np.ndarray | None:
        """What the world's scanner reads at state ``i`` along robot-frame ``bearings``
        from the laser's offset (None without a placeable scanner)."""
        sim = self.placed(i)
        if not isinstance(sim, RangeScanner):
            return None
        return np.asarray(sim.range_scan(np.asarray(bearings, float), self.laser.max_range,
                                         offset=self.laser.offset), dtype=float)

    def camera_ranges(self, i: int, bearings: np.ndarray) -> np.ndarray | None:
        """The camera's field at state ``i``: the scanner's ranges along ``bearings`` from
        the camera's offset, to the camera's range (None without a placeable scanner)."""
        sim = self.placed(i)
        if not isinstance(sim, RangeScanner):
            return None
        return np.asarray(sim.range_scan(np.asarray(bearings, float), self.camera.max_range,
                                         offset=self.camera.offset), dtype=float)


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
    robot = config.get("robot")
    if not robot:
        raise ArbiterInputError(f"{out}: experiment.json names no robot; expected the experiment's 'robot'")
    spec = reg.get("robot", robot)
    options = {"robot_radius": spec.radius, **dict(stage.get("world_options") or {})}
    sim = reg.open_world(rec["world"], **options)
    if not callable(getattr(sim, "world_map", None)):
        raise ArbiterInputError(f"world {rec['world']!r} gives no world_map(); a replay needs its geometry")
    world_map = sim.world_map()
    laser, camera = sensor_fields(reg, spec, config.get("components") or {})
    delta = float(config.get("delta") or spec.delta)
    closed = door_closed_at(trace, len(world_map.doors))
    return RunScene(rec, trace, world_map, laser, camera, list(meta.get("antibodies") or []),
                    list(meta.get("antigens") or []), delta, closed, sim, robot,
                    dict(config.get("components") or {}), reg)


def door_closed_at(trace: Mapping[str, np.ndarray], n_doors: int) -> np.ndarray:
    """Per door, the first state at which the trace records it closed: an iteration whose
    ``doors_closed`` row has it, else the end state (n) by ``end_doors_closed``; the
    number of states where never (a trace without door columns: never)."""
    n = len(trace["time"])
    states = n + int("end_pose" in trace)
    out = np.full(n_doors, states, dtype=np.int64)
    rows = np.asarray(trace.get("doors_closed", np.zeros((0, n_doors), bool)), dtype=bool).reshape(-1, n_doors)
    if len(rows):
        ever = rows.any(axis=0)
        out[ever] = rows[:, ever].argmax(axis=0)
    end = trace.get("end_doors_closed")
    if end is not None and len(end) == n_doors:
        out[np.asarray(end, bool) & (out >= states)] = n
    return out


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

def sensor_origin(pose: tuple[float, float, float], offset: tuple[float, float]) -> tuple[float, float]:
    """A robot-frame ``offset`` in world coordinates at ``pose``."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    return x + c * offset[0] - s * offset[1], y + s * offset[0] + c * offset[1]


def markers_in_view(scene: RunScene, i: int) -> list[int]:
    """Doors whose markers the world's camera model sees at state ``i`` (its
    ``visible_markers`` with the camera's field, range and offset), nearest first;
    none without a placeable camera."""
    sim = scene.placed(i)
    if not isinstance(sim, MarkerCamera):
        return []
    sightings = sim.visible_markers(math.radians(scene.camera.fov), scene.camera.max_range,
                                    offset=scene.camera.offset)
    return [int(m.marker) for m in sightings]
