"""The Pioneer 3-DX in a compiled episode (:mod:`arbiter_core.fused`): its SICK laser and rear
sonar ring, bound with the paper's robot model (:mod:`arbiter_core.robotkit.fused`) as one
robot part.

:func:`arbiter_pioneer.fused_build.robot_part` packs the components' parameters and the
episode's current readings into the state ``R``, laid out as
:mod:`arbiter_core.robotkit.fused_sensing` says, with the Pioneer's own scalars and arrays
below after the shared ones. ``R[4]`` is the world's scan plan for the laser. Each read does
what its sensor does, in the same order of operations; the world is asked through the world
part's ``world_scan`` and ``world_cast_from``.
"""
from __future__ import annotations

import numpy as np

from arbiter_core.fused import fview
from arbiter_core.kernels import jitable
from arbiter_core.robotkit import fused_sensing as S
from arbiter_core.robotkit.fused import FUNCTIONS as MODEL
from arbiter_core.robotkit.fused_sensing import L_OFFX, L_OFFY, L_RANGE, RANGES, laser_metrics, numpy_sum

from .kernels import noisy_ranges

# The Pioneer's float scalars (laser noise, sonar) and int scalars and array slots, after the shared ones.
L_SIGMA, L_ON_MAX, S_MIN, S_MAX = range(S.N_FLOATS, S.N_FLOATS + 4)
N_FLOATS = S.N_FLOATS + 4
NOISE_K, RAYS, N_RAYS, BLOCK, NOISE, SONAR = range(S.N_INTS, S.N_INTS + 6)
N_INTS = S.N_INTS + 6


@jitable
def laser_read(R, W, slot):
    """:meth:`LaserSensor.read` into ``slot``: the scan, its noise (blocks of rows drawn from
    the sensors' generator as the sensor draws them), then the metrics :class:`LaserScan` keeps."""
    f, i = R[0], R[1]
    n = i[S.N]
    r = fview(R, RANGES, 3 * n).reshape(3, n)[slot]
    world_scan(W, R[4], f[L_OFFX], f[L_OFFY], f[L_RANGE], r)
    if f[L_SIGMA] > 0.0:
        block = fview(R, NOISE, i[BLOCK] * n).reshape(i[BLOCK], n)
        k = i[NOISE_K]
        if k >= i[BLOCK]:
            fresh = R[3].normal(0.0, f[L_SIGMA], (i[BLOCK], n))
            for a in range(i[BLOCK]):
                for b in range(n):
                    block[a, b] = fresh[a, b]
            k = 0
        i[NOISE_K] = k + 1
        noisy_ranges(r, block[k], f[L_RANGE], f[L_ON_MAX] != 0.0, r)
    laser_metrics(R, slot)


@jitable
def sonar_eav(R, W):
    """E_av of the rear ring now (:class:`SonarScan`): each transducer's nearest return over
    its rays, clipped to [min range, max range], averaged as numpy sums."""
    f, i = R[0], R[1]
    rays, n_rays = i[RAYS], i[N_RAYS]
    ring = fview(R, SONAR, 3 * n_rays)                     # the rays' bearings, then their origins
    raw = np.empty(n_rays)
    world_cast_from(W, ring[:n_rays], ring[n_rays:].reshape(n_rays, 2), f[S_MAX], raw)
    n = n_rays // rays
    out = np.empty(n)
    for t in range(n):
        low = raw[t * rays]
        for q in range(1, rays):
            low = raw[t * rays + q] if raw[t * rays + q] < low else low
        low = f[S_MIN] if low < f[S_MIN] else low
        out[t] = f[S_MAX] if low > f[S_MAX] else low
    return numpy_sum(out) / n


#: The robot functions this part binds, by the fused loop's names.
FUNCTIONS = {**MODEL, "laser_read": laser_read, "rear_eav": sonar_eav}
