"""Building a robot's compiled part (:mod:`.fused`) from an episode's components and readings:
what every robot's builder shares.

A robot's builder (its ``RobotSpec.fused``) checks that every component is its built-in one,
then calls :func:`pack` with the arrays and scalars of its own sensors, :func:`load` with the
episode's current readings, and returns the part with :func:`finisher`'s write-back.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from ..fused import Heaps
from . import fused_sensing as L
from .antibodies import FixedAntibody, ReactiveAntibody
from .fused import RULE_IDS, kind_of
from .rules import OPTIONS


def rule_ids(reinforcer: Any) -> list[int] | None:
    """The compiled rule of each antigen, or None if one of its rules is not reproduced."""
    rules = [RULE_IDS.get(rule.name) for rule, _ in reinforcer.rules]
    return None if None in rules else rules


def sensors_as_named(antibodies: Sequence[Any], expected: Sequence[type]) -> bool:
    """Whether ``antibodies`` are exactly the classes ``expected`` (Table 2 order), the reactive
    ones reading the sensors their class names."""
    if len(antibodies) != len(expected) or any(type(a) is not c for a, c in zip(antibodies, expected)):
        return False
    return all(a.sensor == a.sensor_param for a in antibodies if isinstance(a, ReactiveAntibody))


def pack(n_floats: int, n_ints: int, laser: Any, geometry: Any, camera: Any, detector: Any,
         antibodies: Sequence[Any], reinforcer: Any, K: int,
         extra: Iterable[tuple[str, int, Any, Any]] = ()) -> tuple:
    """The heaps of a robot's state (``n_floats`` and ``n_ints`` scalars, the shared ones first)
    and a view of each array by name: the shared arrays, then ``extra`` (name, offset slot,
    array, dtype). ``camera`` None: a robot run without its camera. The robot sets its own
    scalars afterwards."""
    n, N, Lg = geometry.n, len(antibodies), len(detector.priorities)
    h = Heaps(n_floats, n_ints)
    keys = []
    for key, slot, array, dtype in (
            ("bearings", L.BEARINGS, geometry.bearings, np.float64), ("ranges", L.RANGES, np.zeros((3, n)), np.float64),
            ("metrics", L.METRICS, np.zeros((3, 6)), np.float64),
            ("blobs", L.BLOBS, np.zeros((3, K, 4)), np.float64), ("sightings", L.SIGHTINGS, np.zeros((K, 5)), np.float64),
            ("ab_f", L.AB_F, _antibody_table(antibodies), np.float64),
            ("rule_opts", L.RULE_OPTS, _rule_options(reinforcer, Lg), np.float64),
            ("sectors", L.SECTORS, geometry.sectors, np.int64), ("ahead", L.AHEAD, geometry.ahead_first, np.int64),
            ("group", L.GROUP, [-1] + list(detector._group[1:]), np.int64),
            ("prio", L.PRIO, detector.priorities, np.int64),
            ("kind", L.KIND, [kind_of(a) for a in antibodies], np.int64),
            ("rule", L.RULE, rule_ids(reinforcer), np.int64), ("presenting", L.PRESENTING, np.zeros(Lg), np.bool_),
            ("reverse", L.REVERSE, [q in reinforcer.reverse_antibodies for q in range(N)], np.bool_), *extra):
        h.put(slot, array, dtype)
        keys.append(key)
    f, i, b, made = h.build()
    views = dict(zip(keys, made))
    f[[L.L_RANGE, L.L_OFFX, L.L_OFFY]] = geometry.max_range, laser.offset[0], laser.offset[1]
    if camera is not None:
        f[L.HFOV:L.VFOV + 1] = (camera._hfov, camera.max_range, camera.offset[0], camera.offset[1], camera._half,
                                camera._px_h, camera._px_v, camera._vfov)
    f[L.OBJECT_D:L.FAILS + 1] = (
        detector.object_distance, detector.zav_threshold, detector.stall_distance, detector.blocked_distance,
        float(detector.first_iteration_stalled), np.nan if detector._prev is None else detector._prev,
        np.nan if detector.last_moved is None else detector.last_moved,
        reinforcer.success, reinforcer.failure, reinforcer.collision_factor, float(reinforcer.collision_fails))
    i[[L.BEFORE, L.AFTER, L.CAMERA_ON, L.N, L.K, L.N_AB, L.N_AG]] = 0, 1, camera is not None, n, K, N, Lg
    return f, i, b, views


def _antibody_table(antibodies: Sequence[Any]) -> np.ndarray:
    """Per antibody (v, omega, 0) for a fixed one, (v, gain, max turn) for a reactive one."""
    return np.array([(a._cmd[0], a._cmd[1], 0.0) if isinstance(a, FixedAntibody) else (a.v, a.gain, a.max_turn)
                     for a in antibodies])


def _rule_options(reinforcer: Any, n_antigens: int) -> np.ndarray:
    """Per antigen its rule's options, in OPTIONS' order (0 for options the rule has not)."""
    opts = np.zeros((n_antigens, len(OPTIONS)))
    for j, (_, given) in enumerate(reinforcer.rules):
        for name, value in given.items():
            opts[j, OPTIONS.index(name)] = value
    return opts


def load(i: np.ndarray, views: Mapping[str, np.ndarray], scan: Any, view: Any, odometry: Any,
         presentation: Any) -> None:
    """The episode's current readings (``scan`` a LaserScan, ``view`` a BlobView or None for no
    camera, ``odometry``) into slot 0 (before) as the Python readings hold them, and its
    presentation."""
    views["ranges"][0] = scan.ranges
    views["metrics"][0] = (scan.z_min, scan.z_av, scan.z_min_index, scan.z_max_bearing, scan.z_min_bearing,
                           odometry.total)
    for q, blob in enumerate(view.blobs if view is not None else ()):
        views["blobs"][0, q] = (blob.marker, blob.bearing, blob.area, blob.distance)
    i[L.N_BLOBS] = len(view.blobs) if view is not None else 0
    views["presenting"][sorted(presentation.presenting)] = True
    i[L.DOMINANT] = presentation.dominant


def finisher(f: np.ndarray, detector: Any, sensors: Iterable[Any], more: Callable[[], None]) -> Callable[[], None]:
    """The part's ``finish``: the detector's memory of the previous odometer total written back,
    the sensors' reuse-while-still memos cleared, then ``more`` (the robot's own)."""
    def finish() -> None:
        more()
        detector._prev = float(f[L.PREV])
        detector.last_moved = None if np.isnan(f[L.LAST_MOVED]) else float(f[L.LAST_MOVED])
        for s in sensors:
            s._memo.clear()

    return finish
