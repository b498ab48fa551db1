"""Building the Pioneer's fused part (:mod:`.fused`) from an episode's components and readings.

:func:`robot_part` is ``PIONEER3DX.fused``: None unless every component is the built-in one
with options the compiled robot reproduces, else the state tuple and the robot functions.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.fused import FusedPart, Heaps
from arbiter_core.robotkit.antibodies import FixedAntibody
from arbiter_core.robotkit.rules import OPTIONS

from . import fused_sensing as L
from .antibodies import ANTIBODIES
from .camera import BlobCamera, BlobView
from .detector import PioneerDetector
from .fused import FIXED, FUNCTIONS, KINDS, RULE_IDS
from .laser import LaserScan, LaserSensor
from .odometry import Odometry, OdometrySensor
from .reinforcer import PioneerReinforcer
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
    f, i, b, views = _pack(laser, sonar, camera, detector, antibodies, reinforcer, rules,
                           max(1, world.offers["n_markers"]))
    _load(f, i, b, views, readings, presentation)
    state = (f, i, b, laser._rng, plan)

    def finish() -> None:
        if laser.noise > 0:
            laser._noise[...] = views["noise"]
            laser._k = int(i[L.NOISE_K])
        detector._prev = float(f[L.PREV])
        detector.last_moved = None if np.isnan(f[L.LAST_MOVED]) else float(f[L.LAST_MOVED])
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


def _pack(laser: LaserSensor, sonar: SonarSensor, camera: BlobCamera, detector: PioneerDetector,
          antibodies: Sequence[Any], reinforcer: PioneerReinforcer, rules: list[int], K: int) -> tuple:
    """The heaps of the robot state: scalars at their places, arrays behind them."""
    g = laser.geometry
    n, N, Lg = g.n, len(antibodies), len(detector.priorities)
    h = Heaps(L.N_FLOATS, L.N_INTS)
    views = {}
    for key, slot, array, dtype in (
            ("bearings", L.BEARINGS, g.bearings, np.float64), ("ranges", L.RANGES, np.zeros((3, n)), np.float64),
            ("metrics", L.METRICS, np.zeros((3, 6)), np.float64),
            ("noise", L.NOISE, laser._noise if laser._noise is not None else np.zeros((laser.NOISE_BLOCK, n)),
             np.float64),
            ("sonar", L.SONAR, np.concatenate([sonar._all_bearings, np.ravel(sonar._all_origins)]), np.float64),
            ("blobs", L.BLOBS, np.zeros((3, K, 4)), np.float64), ("sightings", L.SIGHTINGS, np.zeros((K, 5)), np.float64),
            ("ab_f", L.AB_F, _antibody_table(antibodies), np.float64),
            ("rule_opts", L.RULE_OPTS, _rule_options(reinforcer, Lg), np.float64),
            ("sectors", L.SECTORS, g.sectors, np.int64), ("ahead", L.AHEAD, g.ahead_first, np.int64),
            ("group", L.GROUP, [-1] + list(detector._group[1:]), np.int64),
            ("prio", L.PRIO, detector.priorities, np.int64),
            ("kind", L.KIND, [FIXED if isinstance(a, FixedAntibody) else KINDS[type(a)] for a in antibodies],
             np.int64),
            ("rule", L.RULE, rules, np.int64), ("presenting", L.PRESENTING, np.zeros(Lg), np.bool_),
            ("reverse", L.REVERSE, [q in reinforcer.reverse_antibodies for q in range(N)], np.bool_)):
        h.put(slot, array, dtype)
        views[key] = len(views)
    f, i, b, made = h.build()
    views = {k: made[q] for k, q in views.items()}
    f[:L.N_FLOATS] = (g.max_range, laser.noise, laser.offset[0], laser.offset[1], float(laser.noise_on_max),
                      camera._hfov, camera.max_range, camera.offset[0], camera.offset[1], camera._half, camera._px_h,
                      camera._px_v, camera._vfov, sonar.min_range, sonar.max_range,
                      detector.object_distance, detector.zav_threshold, detector.stall_distance,
                      detector.blocked_distance, float(detector.first_iteration_stalled),
                      np.nan if detector._prev is None else detector._prev,
                      np.nan if detector.last_moved is None else detector.last_moved,
                      reinforcer.success, reinforcer.failure, reinforcer.collision_factor,
                      float(reinforcer.collision_fails))
    i[:L.N_BLOBS] = (0, 1, laser._k if laser._noise is not None else laser.NOISE_BLOCK, sonar.rays,
                     len(sonar._all_bearings), detector.sonar is not None, detector.camera is not None, 0, n, K, N, Lg,
                     laser.NOISE_BLOCK)
    return f, i, b, views


def _antibody_table(antibodies: Sequence[Any]) -> np.ndarray:
    """Per antibody (v, omega, 0) for a fixed one, (v, gain, max turn) for a reactive one."""
    return np.array([(a._cmd[0], a._cmd[1], 0.0) if isinstance(a, FixedAntibody) else (a.v, a.gain, a.max_turn)
                     for a in antibodies])


def _rule_options(reinforcer: PioneerReinforcer, n_antigens: int) -> np.ndarray:
    """Per antigen its rule's options, in OPTIONS' order (0 for options the rule has not)."""
    opts = np.zeros((n_antigens, len(OPTIONS)))
    for j, (_, given) in enumerate(reinforcer.rules):
        for name, value in given.items():
            opts[j, OPTIONS.index(name)] = value
    return opts


def _load(f: np.ndarray, i: np.ndarray, b: np.ndarray, views: Mapping[str, np.ndarray],
          readings: Mapping[str, Any], presentation: Any) -> None:
    """The episode's current readings into slot 0 (before) as the Python readings hold them, and
    its presentation."""
    scan, view = readings["laser"], readings["camera"]
    views["ranges"][0] = scan.ranges
    views["metrics"][0] = (scan.z_min, scan.z_av, scan.z_min_index, scan.z_max_bearing, scan.z_min_bearing,
                           readings["odometry"].total)
    for q, blob in enumerate(view.blobs):
        views["blobs"][0, q] = (blob.marker, blob.bearing, blob.area, blob.distance)
    i[L.N_BLOBS] = len(view.blobs)
    views["presenting"][sorted(presentation.presenting)] = True
    i[L.DOMINANT] = presentation.dominant
