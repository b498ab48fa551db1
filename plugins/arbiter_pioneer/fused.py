"""The Pioneer 3-DX in a compiled episode (:mod:`arbiter_core.fused`): sensors, Table 1's detector,
Table 2's antibodies and the RL scores, as one robot part.

:func:`arbiter_pioneer.fused_build.robot_part` packs the components' parameters and the
episode's current readings into a state tuple ``R`` and binds the robot functions below. Each
does what its component does, in the same order of operations.
"""
from __future__ import annotations

import math
import numpy as np

from arbiter_core.kernels import jitable

from .antibodies import TrackBlobs, WanderMax, WanderMin
from .fused_sensing import (AREA, BEARING, BLOBS, FRESH, IMIN, MARKER, METRICS, N_BLOBS, SECTORS, SLOTS,
                            TOTALS, ZAV, ZMAX_BEARING, ZMIN, ZMIN_BEARING, camera_read, laser_read,
                            odometry_read, sonar_eav)
from .rules import OPTIONS

# The robot's own slots of R, after the sensors' (fused_sensing).
DET_F, GROUP, PRIO, DET_FLAGS, PRESENTING, DOMINANT = range(20, 26)
KIND, AB_F, RF_F, RULE, RULE_OPTS, REVERSE = range(26, 32)
# DET_F: object distance, Z_av threshold, stall distance, blocked distance, first iteration
# stalled (0/1), the previous odometer total, the last distance moved (NaN: none).
OBJECT_D, ZAV_T, STALL_D, BLOCKED_D, FIRST_STALLED, PREV, LAST_MOVED = range(7)
STALLED, BLOCKED_BEHIND, MARKER_SEEN, OPEN, CLOSE, OBJECT_CENTRE = 5, 6, 7, 3, 4, 1
# Antibody kinds and AB_F columns (v, omega; or v, gain, max turn).
FIXED, WANDER_MAX, WANDER_MIN, TRACK_BLOBS = range(4)
KINDS = {WanderMax: WANDER_MAX, WanderMin: WANDER_MIN, TrackBlobs: TRACK_BLOBS}
# RF_F: success, failure, collision factor, collision fails (0/1).
SUCCESS, FAILURE, FACTOR, FAILS = range(4)
#: The rules reproduced here, by name (rules.RULES); any other keeps the episode on the plugin path.
RULE_IDS = {name: k for k, name in enumerate((
    "grew", "grew_not_reversing", "grew_by_margin", "cleared", "grew_reverse_centre_only", "distance",
    "distance_no_object", "distance_zav", "zav_grew", "moved", "moved_clear", "marker_progress",
    "marker_approach"))}
MIN_GROWTH, MARGIN, OBJECT_DISTANCE, FORWARD_DISTANCE, STALL_DISTANCE = (OPTIONS.index(k) for k in (
    "min_growth", "margin", "object_distance", "forward_distance", "stall_distance"))


@jitable
def robot_presentation(R, presenting):
    mask = R[PRESENTING]
    for j in range(len(mask)):
        presenting[j] = mask[j]
    return R[DOMINANT][0]


@jitable
def _turn(error, gain, max_turn):
    """antibodies.turn_law."""
    w = gain * error
    return max_turn if w > max_turn else (-max_turn if w < -max_turn else w)


@jitable
def robot_command(R, W, chosen, k):
    """(v, omega) of antibody ``chosen`` at physics step ``k`` of the iteration: from the
    readings before it at k = 0, from a fresh reading of what it needs after that."""
    kind, f = R[KIND][chosen], R[AB_F][chosen]
    if kind == FIXED:
        return f[0], f[1]
    slot = R[SLOTS][0]
    if k > 0:
        slot = FRESH
        if kind == TRACK_BLOBS:
            camera_read(R, W, FRESH)
        else:
            laser_read(R, W, FRESH)
    if kind == WANDER_MAX:
        return f[0], _turn(R[METRICS][slot, ZMAX_BEARING], f[1], f[2])
    if kind == WANDER_MIN:
        b = R[METRICS][slot, ZMIN_BEARING]
        return f[0], _turn(b - math.pi if b >= 0 else b + math.pi, f[1], f[2])
    if R[N_BLOBS][slot] == 0:
        return f[0], 0.0
    return f[0], _turn(R[BLOBS][slot, 0, BEARING], f[1], f[2])


@jitable
def robot_sense(R, W):
    """The readings after an iteration: laser, camera, odometry (the sonar is cast when E_av is needed)."""
    after = R[SLOTS][1]
    laser_read(R, W, after)
    camera_read(R, W, after)
    odometry_read(R, W, after)


@jitable
def robot_advance(R, W, done):
    """The readings after become the readings before; unless ``done``, their antigens (:func:`detect`)."""
    slots = R[SLOTS]
    slots[0], slots[1] = slots[1], slots[0]
    if not done:
        detect(R, W)


@jitable
def detect(R, W):
    """:meth:`PioneerDetector.detect` on the readings before."""
    slot, f, mask = R[SLOTS][0], R[DET_F], R[PRESENTING]
    m = R[METRICS][slot]
    order = np.empty(5, dtype=np.int64)
    n = 0
    if m[ZMIN] < f[OBJECT_D]:
        order[n] = R[GROUP][R[SECTORS][int(m[IMIN])]]
        n += 1
    order[n] = OPEN if m[ZAV] >= f[ZAV_T] else CLOSE
    n += 1
    total, prev = R[TOTALS][slot], f[PREV]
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
        if R[DET_FLAGS][0] and sonar_eav(R, W) < f[BLOCKED_D]:
            order[n] = BLOCKED_BEHIND
            n += 1
    if R[DET_FLAGS][1] and R[N_BLOBS][slot] > 0:
        order[n] = MARKER_SEEN
        n += 1
    prio = R[PRIO]
    for j in range(len(mask)):
        mask[j] = False
    dom = order[0]
    for q in range(n):
        mask[order[q]] = True
        if prio[order[q]] > prio[dom]:
            dom = order[q]
    R[DOMINANT][0] = dom


@jitable
def robot_score(R, chosen, collided, doors, distance, elapsed, d):
    """:meth:`PioneerReinforcer.score`: tau by the rule of the dominant antigen ``d``."""
    f = R[RF_F]
    if collided and f[FAILS] != 0.0:
        return f[FAILURE] * f[FACTOR]
    if succeeded(R, chosen, doors, d):
        return f[SUCCESS]
    return f[FAILURE] * (f[FACTOR] if collided else 1.0)


@jitable
def succeeded(R, chosen, doors, d):
    """Whether the iteration succeeded by the rule of antigen ``d`` (:data:`rules.RULES`)."""
    rule, o = R[RULE][d], R[RULE_OPTS][d]
    before, after = R[SLOTS][0], R[SLOTS][1]
    zb, za = R[METRICS][before], R[METRICS][after]
    reversing = R[REVERSE][chosen]
    travelled = R[TOTALS][after] - R[TOTALS][before]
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
    before, after = R[SLOTS][0], R[SLOTS][1]
    if R[N_BLOBS][before] == 0:
        return False
    was, now = R[BLOBS][before, 0], R[BLOBS][after]
    for q in range(R[N_BLOBS][after]):
        if now[q, MARKER] == was[MARKER]:
            grew = now[q, AREA] > was[AREA] + min_growth
            if approach:
                return grew and abs(now[q, BEARING]) <= abs(was[BEARING])
            return grew or abs(now[q, BEARING]) < abs(was[BEARING])
    return False


#: The robot functions this part binds, by the fused loop's names.
FUNCTIONS = {f.__name__: f for f in (robot_presentation, robot_command, robot_sense, robot_score, robot_advance)}
