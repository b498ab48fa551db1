"""The paper's robot model in a compiled episode (:mod:`arbiter_core.fused`): Table 1's
detector, Table 2's antibodies and the RL scores, as the robot functions of any robot's part.

Each does what its component (:mod:`.antigens`, :mod:`.antibodies`, :mod:`.reinforcer`,
:mod:`.rules`) does, in the same order of operations, over the state ``R`` that
:mod:`.fused_sensing` lays out. What differs between robots is bound with the robot's
part, by name, beside :data:`FUNCTIONS`: ``laser_read(R, W, slot)`` (its laser's scan into
reading slot ``slot``, then :func:`~.fused_sensing.laser_metrics`) and ``rear_eav(R, W)``
(E_av behind the robot for "blocked behind", when the readings before an iteration are
detected).
"""
from __future__ import annotations

import math

import numpy as np

from ..fused import bview, fview, iview
from ..kernels import jitable
from .antibodies import FixedAntibody, TrackBlobs, WanderMax, WanderMin
from .antigens import BLOCKED_BEHIND, CLOSE, MARKER as MARKER_SEEN, OBJECT_CENTRE, OPEN, STALLED
from .fused_sensing import (AB_F, AFTER, AREA, BEARING, BEFORE, BLOCKED_D, DOMINANT, FACTOR, FAILS, FAILURE,
                            FIRST_STALLED, FRESH, GROUP, HAS_CAMERA, HAS_REAR, IMIN, KIND, LAST_MOVED, MARKER,
                            N_AB, N, N_AG, N_BLOBS, OBJECT_D, PREV, PRESENTING, PRIO, RULE, RULE_OPTS, REVERSE,
                            SECTORS, STALL_D, SUCCESS, TOTAL, ZAV, ZAV_T, ZMAX_BEARING, ZMIN, ZMIN_BEARING, blobs,
                            camera_read, metrics, odometry_read)
from .rules import OPTIONS

# Antibody kinds; AB_F's columns are (v, omega) for a fixed antibody, (v, gain, max turn) else.
FIXED, WANDER_MAX, WANDER_MIN, TRACK_BLOBS = range(4)
KINDS = {FixedAntibody: FIXED, WanderMax: WANDER_MAX, WanderMin: WANDER_MIN, TrackBlobs: TRACK_BLOBS}
#: The rules reproduced here, by name (rules.RULES); any other keeps the episode on the plugin path.
RULE_IDS = {name: k for k, name in enumerate((
    "grew", "grew_not_reversing", "grew_by_margin", "cleared", "grew_reverse_centre_only", "distance",
    "distance_no_object", "distance_zav", "zav_grew", "moved", "moved_clear", "marker_progress",
    "marker_approach"))}
MIN_GROWTH, MARGIN, OBJECT_DISTANCE, FORWARD_DISTANCE, STALL_DISTANCE = (OPTIONS.index(k) for k in (
    "min_growth", "margin", "object_distance", "forward_distance", "stall_distance"))


def kind_of(antibody: object) -> int:
    """The kind of a Table 2 antibody (its class's base in :mod:`.antibodies`)."""
    return next(k for cls, k in KINDS.items() if isinstance(antibody, cls))


@jitable
def robot_presentation(R, presenting):
    mask = bview(R, PRESENTING, R[1][N_AG])
    for j in range(len(mask)):
        presenting[j] = mask[j]
    return R[1][DOMINANT]


@jitable
def _turn(error, gain, max_turn):
    """antibodies.turn_law."""
    w = gain * error
    return max_turn if w > max_turn else (-max_turn if w < -max_turn else w)


@jitable
def robot_command(R, W, chosen, k):
    """(v, omega) of antibody ``chosen`` at physics step ``k`` of the iteration: from the
    readings before it at k = 0, from a fresh reading of what it needs after that."""
    i = R[1]
    kind = iview(R, KIND, i[N_AB])[chosen]
    f = fview(R, AB_F, 3 * i[N_AB]).reshape(i[N_AB], 3)[chosen]
    if kind == FIXED:
        return f[0], f[1]
    slot = i[BEFORE]
    if k > 0:
        slot = FRESH
        if kind == TRACK_BLOBS:
            camera_read(R, W, FRESH)
        else:
            laser_read(R, W, FRESH)
    m = metrics(R)[slot]
    if kind == WANDER_MAX:
        return f[0], _turn(m[ZMAX_BEARING], f[1], f[2])
    if kind == WANDER_MIN:
        b = m[ZMIN_BEARING]
        return f[0], _turn(b - math.pi if b >= 0 else b + math.pi, f[1], f[2])
    if i[N_BLOBS + slot] == 0:
        return f[0], 0.0
    return f[0], _turn(blobs(R)[slot, 0, BEARING], f[1], f[2])


@jitable
def robot_sense(R, W):
    """The readings after an iteration: laser, camera, odometry (a rear E_av is read when needed)."""
    after = R[1][AFTER]
    laser_read(R, W, after)
    camera_read(R, W, after)
    odometry_read(R, W, after)


@jitable
def robot_advance(R, W, done):
    """The readings after become the readings before; unless ``done``, their antigens (:func:`detect`)."""
    i = R[1]
    i[BEFORE], i[AFTER] = i[AFTER], i[BEFORE]
    if not done:
        detect(R, W)


@jitable
def detect(R, W):
    """:meth:`Table1Detector.detect` on the readings before."""
    f, i = R[0], R[1]
    slot = i[BEFORE]
    m = metrics(R)[slot]
    order = np.empty(5, dtype=np.int64)
    n = 0
    if m[ZMIN] < f[OBJECT_D]:
        order[n] = iview(R, GROUP, 7)[iview(R, SECTORS, i[N])[int(m[IMIN])]]
        n += 1
    order[n] = OPEN if m[ZAV] >= f[ZAV_T] else CLOSE
    n += 1
    total, prev = m[TOTAL], f[PREV]
    f[PREV] = total
    if prev != prev:
        f[LAST_MOVED] = np.nan
        stalled = f[FIRST_STALLED] != 0.0
    else:
        f[LAST_MOVED] = total - prev
        stalled = total - prev < f[STALL_D]
    if stalled:
        order[n] = STALLED
        n += 1
        if i[HAS_REAR] and rear_eav(R, W) < f[BLOCKED_D]:
            order[n] = BLOCKED_BEHIND
            n += 1
    if i[HAS_CAMERA] and i[N_BLOBS + slot] > 0:
        order[n] = MARKER_SEEN
        n += 1
    prio, mask = iview(R, PRIO, i[N_AG]), bview(R, PRESENTING, i[N_AG])
    for j in range(len(mask)):
        mask[j] = False
    dom = order[0]
    for q in range(n):
        mask[order[q]] = True
        if prio[order[q]] > prio[dom]:
            dom = order[q]
    i[DOMINANT] = dom


@jitable
def robot_score(R, chosen, collided, doors, distance, elapsed, d):
    """:meth:`Table1Reinforcer.score`: tau by the rule of the dominant antigen ``d``."""
    f = R[0]
    if collided and f[FAILS] != 0.0:
        return f[FAILURE] * f[FACTOR]
    if succeeded(R, chosen, doors, d):
        return f[SUCCESS]
    return f[FAILURE] * (f[FACTOR] if collided else 1.0)


@jitable
def succeeded(R, chosen, doors, d):
    """Whether the iteration succeeded by the rule of antigen ``d`` (:data:`rules.RULES`)."""
    i = R[1]
    rule = iview(R, RULE, i[N_AG])[d]
    o = fview(R, RULE_OPTS, 5 * i[N_AG]).reshape(i[N_AG], 5)[d]
    zb, za = metrics(R)[i[BEFORE]], metrics(R)[i[AFTER]]
    reversing = bview(R, REVERSE, i[N_AB])[chosen]
    travelled = za[TOTAL] - zb[TOTAL]
    grew = za[ZMIN] > zb[ZMIN] + o[MIN_GROWTH]
    forward = not reversing and travelled >= o[FORWARD_DISTANCE]
    if rule == 0:
        return grew
    if rule == 1:
        return grew and not reversing
    if rule == 2:
        return za[ZMIN] > zb[ZMIN] + o[MARGIN]
    if rule == 3:
        return za[ZMIN] >= o[OBJECT_DISTANCE]
    if rule == 4:
        return grew and (d == OBJECT_CENTRE or not reversing)
    if rule == 5:
        return forward
    if rule == 6:
        return forward and za[ZMIN] >= o[OBJECT_DISTANCE]
    if rule == 7:
        return forward and za[ZAV] >= zb[ZAV]
    if rule == 8:
        return za[ZAV] > zb[ZAV] + o[MIN_GROWTH]
    if rule == 9:
        return travelled >= o[STALL_DISTANCE]
    if rule == 10:
        return travelled >= o[STALL_DISTANCE] and za[ZMIN] >= o[OBJECT_DISTANCE]
    return _marker(R, doors, o[MIN_GROWTH], rule == 12)


@jitable
def _marker(R, doors, min_growth, approach):
    """rules._marker: a door crossed, or the marker tracked before still in view, grown or
    turned toward the centre (with ``approach``: grown and not turned away)."""
    if doors > 0:
        return True
    i = R[1]
    before, after = i[BEFORE], i[AFTER]
    if i[N_BLOBS + before] == 0:
        return False
    was, now = blobs(R)[before, 0], blobs(R)[after]
    for q in range(i[N_BLOBS + after]):
        if now[q, MARKER] == was[MARKER]:
            grew = now[q, AREA] > was[AREA] + min_growth
            if approach:
                return grew and abs(now[q, BEARING]) <= abs(was[BEARING])
            return grew or abs(now[q, BEARING]) < abs(was[BEARING])
    return False


#: The robot functions every robot's part binds, by the fused loop's names (a robot adds its
#: ``laser_read`` and ``rear_eav``).
FUNCTIONS = {f.__name__: f for f in (robot_presentation, robot_command, robot_sense, robot_score, robot_advance)}
