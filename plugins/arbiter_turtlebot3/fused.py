"""The TurtleBot3 Burger in a compiled episode (:mod:`arbiter_core.fused`): its LDS-01, bound
with the paper's robot model (:mod:`arbiter_core.robotkit.fused`) as one robot part.

:func:`arbiter_turtlebot3.fused_build.robot_part` packs the components' parameters and the
episode's current readings into the state ``R``, laid out as
:mod:`arbiter_core.robotkit.fused_sensing` says, with the Burger's own scalars and arrays
below after the shared ones. The LDS-01 read does what :meth:`LdsSensor.read` and
:class:`LdsScan` do, in the same order of operations: the 360 beams cast densely from the
mount (the world part's ``world_cast``, as the simulator casts a 360 degree fan), the noise
drawn from the sensors' generator for the beams with a return, the clip, the half ahead as
the Table 1 scan and the rear arc's E_av.
"""
from __future__ import annotations

import numpy as np

from arbiter_core.fused import fview, iview
from arbiter_core.kernels import jitable
from arbiter_core.robotkit import fused_sensing as S
from arbiter_core.robotkit.fused import FUNCTIONS as MODEL
from arbiter_core.robotkit.fused_sensing import L_OFFX, L_OFFY, L_RANGE, RANGES, laser_metrics, numpy_sum

from .spec import LDS_PRECISION_FAR, LDS_PRECISION_NEAR, LDS_PRECISION_SPLIT

# The Burger's float scalars (the LDS-01's) and int scalars and array slots, after the shared ones.
RANGE_MIN, NOISE_SCALE = range(S.N_FLOATS, S.N_FLOATS + 2)
N_FLOATS = S.N_FLOATS + 2
# N_ALL beams (ALL_BEARINGS, the scratch ALL), the half ahead's beams (AHEAD_IDX), N_REAR rear
# readings, each the beams CONE_IDX[CONE_START[c]:CONE_START[c + 1]]; E_av per reading slot (EAV).
N_ALL, N_REAR, ALL_BEARINGS, ALL, AHEAD_IDX, CONE_IDX, CONE_START, EAV = range(S.N_INTS, S.N_INTS + 8)
N_INTS = S.N_INTS + 8


@jitable
def lds_read(R, W, slot):
    """:meth:`LdsSensor.read` into ``slot``: the half ahead's ranges and metrics, and E_av."""
    f, i = R[0], R[1]
    n_all, top = i[N_ALL], f[L_RANGE]
    raw = fview(R, ALL, n_all)
    world_cast(W, fview(R, ALL_BEARINGS, n_all), f[L_OFFX], f[L_OFFY], top, raw)
    if f[NOISE_SCALE] > 0.0:
        hits = 0
        for q in range(n_all):
            hits += raw[q] < top
        z = R[3].normal(0.0, 1.0, hits)
        m = 0
        for q in range(n_all):
            r = raw[q]
            if r < top:
                sigma = f[NOISE_SCALE] * (LDS_PRECISION_FAR * r if r >= LDS_PRECISION_SPLIT else LDS_PRECISION_NEAR)
                raw[q] = r + z[m] * sigma
                m += 1
    for q in range(n_all):
        x = raw[q]
        x = f[RANGE_MIN] if x < f[RANGE_MIN] else x
        raw[q] = top if x > top else x
    n = i[S.N]
    ahead, out = iview(R, AHEAD_IDX, n), fview(R, RANGES, 3 * n).reshape(3, n)[slot]
    for q in range(n):
        out[q] = raw[ahead[q]]
    fview(R, EAV, 3)[slot] = rear_mean(R, raw)
    laser_metrics(R, slot)


@jitable
def rear_mean(R, raw):
    """E_av of the ranges ``raw``: the mean (numpy's) of each rear cone's nearest range."""
    n_rear = R[1][N_REAR]
    starts = iview(R, CONE_START, n_rear + 1)
    cones = iview(R, CONE_IDX, starts[n_rear])
    rear = np.empty(n_rear)
    for c in range(n_rear):
        low = raw[cones[starts[c]]]
        for q in range(starts[c] + 1, starts[c + 1]):
            low = raw[cones[q]] if raw[cones[q]] < low else low
        rear[c] = low
    return numpy_sum(rear) / n_rear


@jitable
def lds_eav(R, W):
    """E_av of the readings before the iteration (the LDS-01's rear arc, read with them)."""
    return fview(R, EAV, 3)[R[1][S.BEFORE]]


#: The robot functions this part binds, by the fused loop's names.
FUNCTIONS = {**MODEL, "laser_read": lds_read, "rear_eav": lds_eav}
