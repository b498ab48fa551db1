"""Building the Burger's fused part (:mod:`.fused`) from an episode's components and readings.

:func:`robot_part` is ``TURTLEBOT3.fused``: None unless every component is the built-in one
with options the compiled robot reproduces (the camera may be absent), else the state tuple
and the robot functions.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.fused import FusedPart
from arbiter_core.robotkit import fused_sensing as S
from arbiter_core.robotkit.camera import BlobView
from arbiter_core.robotkit.fused_build import finisher, load, pack, rule_ids, sensors_as_named
from arbiter_core.robotkit.odometry import Odometry

from . import fused as T
from .components import ANTIBODIES, Tb3Camera, Tb3Detector, Tb3Odometry, Tb3Reinforcer
from .lds import LdsScan, LdsSensor

#: The sensor classes by their names; the camera is optional.
SENSORS = {LdsSensor.name: LdsSensor, Tb3Odometry.name: Tb3Odometry, Tb3Camera.name: Tb3Camera}
LDS, ODOMETRY, CAMERA = LdsSensor.name, Tb3Odometry.name, Tb3Camera.name


def robot_part(world: Any, sensors: Mapping[str, Any], detector: Any, antibodies: Sequence[Any],
               reinforcer: Any, readings: Mapping[str, Any], presentation: Any) -> FusedPart | None:
    """The Burger's part of a compiled episode whose world part is ``world``; None where a
    component is not the built-in one, has an option the compiled robot does not reproduce,
    or the world does not cast the LDS-01's fan as the compiled read does."""
    if not _built_in(sensors, detector, antibodies, reinforcer):
        return None
    lds, camera = sensors[LDS], sensors.get(CAMERA)
    if "world_cast" not in world.functions or world.offers["scan_plan"](lds.bearings) is not None:
        return None
    if (camera is not None and camera.round_pixels) or rule_ids(reinforcer) is None or \
            not _readable(readings, camera is not None):
        return None
    cones = [np.asarray(c, dtype=np.int64) for c in lds._rear]
    f, i, b, views = pack(T.N_FLOATS, T.N_INTS, lds, lds.geometry, camera, detector, antibodies, reinforcer,
                          max(1, world.offers["n_markers"]), (
                              ("all_bearings", T.ALL_BEARINGS, lds.bearings, np.float64),
                              ("all", T.ALL, np.zeros(len(lds.bearings)), np.float64),
                              ("eav", T.EAV, np.zeros(3), np.float64),
                              ("ahead_idx", T.AHEAD_IDX, lds._ahead, np.int64),
                              ("cone_idx", T.CONE_IDX, np.concatenate(cones), np.int64),
                              ("cone_start", T.CONE_START, np.cumsum([0] + [len(c) for c in cones]), np.int64)))
    f[[T.RANGE_MIN, T.NOISE_SCALE]] = lds.range_min, lds.noise_scale
    i[[T.N_ALL, T.N_REAR]] = len(lds.bearings), len(cones)
    i[[S.HAS_REAR, S.HAS_CAMERA]] = detector.sonar is not None, detector.camera is not None and camera is not None
    scan = readings[LDS]
    load(i, views, scan, readings.get(CAMERA), readings[ODOMETRY], presentation)
    views["eav"][0] = scan.e_av
    memos = (lds,) if camera is None else (lds, camera)
    return FusedPart(functions=T.FUNCTIONS, state=(f, i, b, lds._rng),
                     finish=finisher(f, detector, memos, lambda: None))


def _built_in(sensors: Mapping[str, Any], detector: Any, antibodies: Sequence[Any], reinforcer: Any) -> bool:
    """Every component the built-in class itself (a subclass may behave otherwise), reading the
    sensors under their own names (E_av from the LDS-01 or none, the camera or none)."""
    if set(sensors) not in (set(SENSORS), set(SENSORS) - {CAMERA}):
        return False
    if any(type(s) is not SENSORS[n] for n, s in sensors.items()):
        return False
    if type(detector) is not Tb3Detector or type(reinforcer) is not Tb3Reinforcer:
        return False
    if (detector.laser, detector.odometry, reinforcer.laser, reinforcer.odometry, reinforcer.camera) != \
            (LDS, ODOMETRY, LDS, ODOMETRY, CAMERA):
        return False
    if detector.sonar not in (None, LDS) or detector.camera not in (None, CAMERA):
        return False
    return sensors_as_named(antibodies, ANTIBODIES)


def _readable(readings: Mapping[str, Any], camera: bool) -> bool:
    view = readings.get(CAMERA)
    return (isinstance(readings.get(LDS), LdsScan) and isinstance(readings.get(ODOMETRY), Odometry)
            and (isinstance(view, BlobView) if camera else view is None))
