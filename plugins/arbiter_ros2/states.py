"""The states of a recorded run that ``arbiter export`` writes: what the robot sensed and did.

Two sources. :func:`rerun_states` runs the run again (its task, planned from its experiment
file, through :class:`~arbiter_core.episode.Episode`: a run is a function of its seed) and
keeps, at every iteration, the readings the robot's sensors gave (with their noise), the
presenting antigens and every command of the antibody (at each ``dt``), provided the new run
makes the same choices as the trace; :func:`traced_states` recomputes the readings from the
compact trace alone, noise-free, at the traced poses, with the mean velocity as the command.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arbiter_core.episode import Episode
from arbiter_core.errors import ArbiterInputError
from arbiter_core.protocols import MarkerSighting, Placement

from .inputs import RobotInputs


@dataclass
class RunState:
    """One state of a run: its time (s), pose, the laser's and sonars' ranges, the camera's
    sightings; for an iteration (not the end state), the commands (t s, v, omega) and the
    ``/arbiter/state`` fields of :func:`~.messages.state_payload` but the names."""

    time: float
    pose: tuple[float, float, float]
    scan: np.ndarray
    sonar: np.ndarray | None
    sightings: list[MarkerSighting]
    commands: list[tuple[float, float, float]] = field(default_factory=list)
    decision: dict[str, Any] | None = None


class TracedWorld:
    """The run's own world (the simulator's geometry and door rule) placed at a traced state:
    its pose and the doors closed by then (the scene's ``placed``). It serves the sensing
    protocols of the placed world (range scans, sonar rays, markers) and is no Simulation,
    so that no sensor reuses a reading across states."""

    def __init__(self, scene: Any):
        if not isinstance(scene.sim, Placement):
            raise ArbiterInputError(f"world {scene.record.get('world')!r} cannot be placed at a traced pose "
                                    "(it implements no Placement protocol); arbiter export needs it to recompute ranges")
        self.scene = scene
        self.at(0)

    def at(self, i: int) -> None:
        """Place the world at state ``i``."""
        self.world = self.scene.placed(i)
        self.pose = self.scene.pose_at(i)

    def range_scan(self, bearings: np.ndarray, max_range: float, *, offset: Any = (0.0, 0.0)) -> np.ndarray:
        """The placed world's own range scan."""
        return self.world.range_scan(bearings, max_range, offset=offset)

    def range_rays(self, origins: np.ndarray, bearings: np.ndarray, max_range: float) -> np.ndarray:
        """The placed world's own rays from many origins."""
        return self.world.range_rays(origins, bearings, max_range)

    def visible_markers(self, fov: float, max_range: float, *, offset: Any = (0.0, 0.0)) -> list:
        """The markers the placed world's camera geometry shows."""
        return self.world.visible_markers(fov, max_range, offset=offset)


def sightings(world: Any, camera: Any) -> list[MarkerSighting]:
    """What the camera model sees of the markers from where the world has the robot."""
    if camera is None:
        return []
    return list(world.visible_markers(math.radians(camera.fov), camera.max_range, offset=camera.offset))


def trace_decision(trace: Mapping[str, np.ndarray], i: int, presenting: Any = None) -> dict[str, Any]:
    return {"iteration": i, "time": float(trace["time"][i]), "presenting": presenting,
            "dominant": int(trace["dominant"][i]), "alpha": int(trace["alpha"][i]), "chosen": int(trace["chosen"][i]),
            "tau": float(trace["tau"][i]), "stalled": bool(trace["stalled"][i]),
            "collided": bool(trace["collided"][i]), "S1": trace["S1"][i] if "S1" in trace else None,
            "concentrations": trace["concentrations"][i] if "concentrations" in trace else None}


def traced_states(scene: Any, robot: RobotInputs) -> list[RunState]:
    """Every state of the run from its compact trace (module docstring)."""
    laser, sonar, camera = robot.laser[1], robot.sonar and robot.sonar[1], robot.camera and robot.camera[1]
    world = TracedWorld(scene)
    out = []
    for i in range(scene.states):
        world.at(i)
        out.append(RunState(scene.time_at(i), world.pose, np.array(laser.read(world).as_array(), dtype=float),
                            None if sonar is None else np.array(sonar.read(world).as_array(), dtype=float),
                            sightings(world, camera),
                            decision=trace_decision(scene.trace, i) if i < scene.n else None))
    for state, nxt in zip(out[:scene.n], out[1:] + out[-1:]):
        dt = max(nxt.time - state.time, 1e-9)
        x, y, th = state.pose
        v = ((nxt.pose[0] - x) * math.cos(th) + (nxt.pose[1] - y) * math.sin(th)) / dt
        w = ((nxt.pose[2] - th + math.pi) % (2 * math.pi) - math.pi) / dt
        state.commands = [(state.time, v, w)]
    return out


def rerun_states(scene: Any, task: Mapping[str, Any]) -> list[RunState] | None:
    """Every state of the run, the run run again from ``task`` (module docstring); None when
    the new run does not make the trace's choices (other code, other plugins)."""
    ep = Episode(**task, record_trace=True, registry=scene.registry, notify=False)
    sim, commands = ep.sim, []
    step = sim.step

    def recording(v: float, omega: float) -> bool:
        commands.append((float(sim.time), float(v), float(omega)))
        return step(v, omega)
    sim.step = recording
    robot = RobotInputs.of(ep.spec, ep.sensors)
    out: list[RunState] = []
    while True:
        r = ep.readings
        out.append(RunState(float(sim.time), tuple(float(v) for v in sim.pose),
                            np.array(r[robot.laser[0]].as_array(), dtype=float),
                            None if robot.sonar is None else np.array(r[robot.sonar[0]].as_array(), dtype=float),
                            sightings(sim, robot.camera and robot.camera[1])))
        if sim.done:
            break
        presenting = tuple(sorted(ep.presentation.presenting))
        first = len(commands)
        rec = ep.step()
        out[-1].commands = commands[first:]
        out[-1].decision = {"iteration": rec.index, "time": rec.time, "presenting": presenting,
                            "dominant": rec.dominant, "alpha": rec.alpha, "chosen": rec.chosen, "tau": rec.tau,
                            "stalled": rec.stalled, "collided": rec.collided, "S1": rec.S1,
                            "concentrations": rec.concentrations}
    t = scene.trace
    same = (len(out) - 1 == scene.n and [s.decision["chosen"] for s in out[:-1]] == t["chosen"].tolist()
            and [s.decision["dominant"] for s in out[:-1]] == t["dominant"].tolist())
    return out if same else None
