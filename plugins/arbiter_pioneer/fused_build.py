"""Building the Pioneer's fused part (:mod:`.fused`) from an episode's components and readings.

:func:`robot_part` is ``PIONEER3DX.fused``: None unless every component is the built-in one
with options the compiled robot reproduces, else the state tuple and the robot functions.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.fused import FusedPart

from .antibodies import ANTIBODIES, FixedAntibody
from .camera import BlobCamera, BlobView
from .detector import PioneerDetector
from .fused import FIXED, FUNCTIONS, KINDS, RULE_IDS
from .fused import DET_F
from .fused_sensing import BLOBS, METRICS, N_BLOBS, NOISE, NOISE_K, RANGES, TOTALS
from .laser import LaserScan, LaserSensor
from .odometry import Odometry, OdometrySensor
from .reinforcer import PioneerReinforcer
from .rules import OPTIONS
from .sonar import SonarSensor

#: The sensor classes by the names the Pioneer's components read them under.
SENSORS = {"laser": LaserSensor, "sonar": SonarSensor, "camera": BlobCamera, "odometry": OdometrySensor}


def robot_part(world: FusedPart, sensors: Mapping[str, Any], detector: Any, antibodies: Sequence[Any],
               reinforcer: Any, readings: Mapping[str, Any], presentation: Any) -> FusedPart | None:
    """The Pioneer's part of a compiled episode whose world part is ``world``; None where a
    component is not the built-in one or has an option the compiled robot does not reproduce."""
    if not _built_in(sensors, detector, antibodies, reinforcer):
        return None
    laser, sonar, camera = sensors["laser"], sensors["sonar"], sensors["camera"]
    plan = world.offers["scan_plan"](laser.geometry.bearings)
    rules = [RULE_IDS.get(rule.name) for rule, _ in reinforcer.rules]
    if plan is None or camera.round_pixels or None in rules or not _readable(readings):
        return None
    state = (_slots(), *_laser(laser, plan), *_sonar(sonar), *_camera(camera, world.offers["n_markers"]),
             np.zeros(3), *_detector(detector, presentation), *_antibodies(antibodies),
             *_reinforcer(reinforcer, rules, len(antibodies)))
    _load(state, readings)

    def finish() -> None:
        if laser.noise > 0:
            laser._noise, laser._k = state[NOISE], int(state[NOISE_K][0])
        f = state[DET_F]
        detector._prev = float(f[5])
        detector.last_moved = None if np.isnan(f[6]) else float(f[6])
        for s in (laser, sonar, camera):
            s._memo.clear()

    return FusedPart(functions=FUNCTIONS, state=state, finish=finish)


def _built_in(sensors: Mapping[str, Any], detector: Any, antibodies: Sequence[Any], reinforcer: Any) -> bool:
    """Every component the built-in class itself (a subclass may behave otherwise), reading the
    sensors under their own names."""
    if set(sensors) != set(SENSORS) or any(type(sensors[n]) is not cls for n, cls in SENSORS.items()):
        return False
    if type(detector) is not PioneerDetector or type(reinforcer) is not PioneerReinforcer:
        return False
    names = (detector.laser, detector.odometry, detector.sonar or "sonar", detector.camera or "camera",
             reinforcer.laser, reinforcer.odometry, reinforcer.camera)
    if names != ("laser", "odometry", "sonar", "camera", "laser", "odometry", "camera"):
        return False
    if len(antibodies) != len(ANTIBODIES) or any(type(a) is not c for a, c in zip(antibodies, ANTIBODIES)):
        return False
    return all(getattr(a, "sensor", None) == a.sensor_param for a in antibodies if type(a) in KINDS)


def _readable(readings: Mapping[str, Any]) -> bool:
    return (isinstance(readings.get("laser"), LaserScan) and isinstance(readings.get("camera"), BlobView)
            and isinstance(readings.get("odometry"), Odometry))


def _slots() -> np.ndarray:
    return np.array([0, 1], dtype=np.int64)


def _laser(laser: LaserSensor, plan: tuple) -> tuple:
    g = laser.geometry
    n = g.n
    block = laser._noise if laser._noise is not None else np.zeros((laser.NOISE_BLOCK, n))
    k = laser._k if laser._noise is not None else laser.NOISE_BLOCK
    f = np.array([g.max_range, laser.noise, laser.offset[0], laser.offset[1], float(laser.noise_on_max)])
    return (f, plan, np.ascontiguousarray(g.bearings), np.ascontiguousarray(g.sectors, dtype=np.int64),
            np.ascontiguousarray(g.ahead_first, dtype=np.int64), laser._rng, block, np.array([k], dtype=np.int64),
            np.zeros((3, n)), np.zeros((3, 5)))


def _sonar(sonar: SonarSensor) -> tuple:
    return (np.array([sonar.min_range, sonar.max_range]), np.ascontiguousarray(sonar._all_bearings),
            np.ascontiguousarray(sonar._all_origins), int(sonar.rays))


def _camera(camera: BlobCamera, n_markers: int) -> tuple:
    f = np.array([camera._hfov, camera.max_range, camera.offset[0], camera.offset[1], camera._half,
                  camera._px_h, camera._px_v, camera._vfov])
    return f, np.zeros((3, max(1, n_markers), 4)), np.zeros(3, dtype=np.int64), np.zeros((max(1, n_markers), 5))


def _detector(detector: PioneerDetector, presentation: Any) -> tuple:
    prev = np.nan if detector._prev is None else detector._prev
    moved = np.nan if detector.last_moved is None else detector.last_moved
    f = np.array([detector.object_distance, detector.zav_threshold, detector.stall_distance,
                  detector.blocked_distance, float(detector.first_iteration_stalled), prev, moved])
    group = np.array([-1] + list(detector._group[1:]), dtype=np.int64)
    mask = np.zeros(len(detector.priorities), dtype=np.bool_)
    mask[sorted(presentation.presenting)] = True
    flags = np.array([detector.sonar is not None, detector.camera is not None], dtype=np.int64)
    return (f, group, np.array(detector.priorities, dtype=np.int64), flags, mask,
            np.array([presentation.dominant], dtype=np.int64))


def _antibodies(antibodies: Sequence[Any]) -> tuple:
    kind = np.array([FIXED if isinstance(a, FixedAntibody) else KINDS[type(a)] for a in antibodies], dtype=np.int64)
    f = np.zeros((len(antibodies), 3))
    for i, a in enumerate(antibodies):
        f[i] = (a._cmd[0], a._cmd[1], 0.0) if isinstance(a, FixedAntibody) else (a.v, a.gain, a.max_turn)
    return kind, f


def _reinforcer(reinforcer: PioneerReinforcer, rules: list[int], N: int) -> tuple:
    f = np.array([reinforcer.success, reinforcer.failure, reinforcer.collision_factor,
                  float(reinforcer.collision_fails)])
    opts = np.zeros((len(rules), len(OPTIONS)))
    for j, (_, given) in enumerate(reinforcer.rules):
        for name, value in given.items():
            opts[j, OPTIONS.index(name)] = value
    reverse = np.array([i in reinforcer.reverse_antibodies for i in range(N)], dtype=np.bool_)
    return f, np.array(rules, dtype=np.int64), opts, reverse


def _load(state: tuple, readings: Mapping[str, Any]) -> None:
    """The episode's current readings into slot 0 (before), as the Python readings hold them."""
    scan, view = readings["laser"], readings["camera"]
    state[RANGES][0] = scan.ranges
    state[METRICS][0] = (scan.z_min, scan.z_av, scan.z_min_index, scan.z_max_bearing, scan.z_min_bearing)
    blobs = state[BLOBS][0]
    for q, b in enumerate(view.blobs):
        blobs[q] = (b.marker, b.bearing, b.area, b.distance)
    state[N_BLOBS][0] = len(view.blobs)
    state[TOTALS][0] = readings["odometry"].total
