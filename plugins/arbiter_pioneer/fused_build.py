"""Building the Pioneer's fused part (:mod:`.fused`) from an episode's components and readings.

:func:`robot_part` is ``PIONEER3DX.fused``: None unless every component is the built-in one
with options the compiled robot reproduces, else the state tuple and the robot functions.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.fused import FusedPart
from arbiter_core.robotkit import fused_sensing as S
from arbiter_core.robotkit.fused_build import finisher, load, pack, rule_ids, sensors_as_named

from . import fused as P
from .antibodies import ANTIBODIES
from .camera import BlobCamera, BlobView
from .detector import PioneerDetector
from .laser import LaserScan, LaserSensor
from .odometry import Odometry, OdometrySensor
from .reinforcer import PioneerReinforcer
from .sonar import SonarSensor

#: The sensor classes by the names the Pioneer's components read them under.
SENSORS = {"laser": LaserSensor, "sonar": SonarSensor, "camera": BlobCamera, "odometry": OdometrySensor}


def robot_part(world: Any, sensors: Mapping[str, Any], detector: Any, antibodies: Sequence[Any],
               reinforcer: Any, readings: Mapping[str, Any], presentation: Any) -> FusedPart | None:
    """The Pioneer's part of a compiled episode whose world part is ``world``; None where a
    component is not the built-in one or has an option the compiled robot does not reproduce."""
    if not _built_in(sensors, detector, antibodies, reinforcer):
        return None
    laser, sonar, camera = sensors["laser"], sensors["sonar"], sensors["camera"]
    plan = world.offers["scan_plan"](laser.geometry.bearings)
    if plan is None or camera.round_pixels or rule_ids(reinforcer) is None or not _readable(readings):
        return None
    noise = laser._noise if laser._noise is not None else np.zeros((laser.NOISE_BLOCK, laser.geometry.n))
    f, i, b, views = pack(P.N_FLOATS, P.N_INTS, laser, laser.geometry, camera, detector, antibodies, reinforcer,
                          max(1, world.offers["n_markers"]), (
                              ("noise", P.NOISE, noise, np.float64),
                              ("sonar", P.SONAR, np.concatenate([sonar._all_bearings, np.ravel(sonar._all_origins)]),
                               np.float64)))
    f[[P.L_SIGMA, P.L_ON_MAX, P.S_MIN, P.S_MAX]] = laser.noise, float(laser.noise_on_max), sonar.min_range, \
        sonar.max_range
    i[[P.NOISE_K, P.RAYS, P.N_RAYS, P.BLOCK]] = (laser._k if laser._noise is not None else laser.NOISE_BLOCK,
                                                  sonar.rays, len(sonar._all_bearings), laser.NOISE_BLOCK)
    i[[S.HAS_REAR, S.HAS_CAMERA]] = detector.sonar is not None, detector.camera is not None
    load(i, views, readings["laser"], readings["camera"], readings["odometry"], presentation)

    def noise_back() -> None:
        if laser.noise > 0:
            laser._noise[...] = views["noise"]
            laser._k = int(i[P.NOISE_K])

    return FusedPart(functions=P.FUNCTIONS, state=(f, i, b, laser._rng, plan),
                     finish=finisher(f, detector, (laser, sonar, camera), noise_back))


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
    return sensors_as_named(antibodies, ANTIBODIES)


def _readable(readings: Mapping[str, Any]) -> bool:
    return (isinstance(readings.get("laser"), LaserScan) and isinstance(readings.get("camera"), BlobView)
            and isinstance(readings.get("odometry"), Odometry))
