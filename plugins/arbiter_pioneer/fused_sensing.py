"""The Pioneer's sensors in a compiled episode (:mod:`arbiter_core.fused`): laser, sonar ring, camera, odometry.

Each read does what the sensor's :meth:`read` and its reading's metrics do, in the same
order of operations, into preallocated slots of the robot's state (:mod:`.fused`): slot
``BEFORE`` and ``AFTER`` hold the readings before and after an iteration (their roles swap
each iteration), ``FRESH`` the readings an antibody takes during one. The world is asked
through the world part's functions (``world_scan``, ``world_cast_from``, ``world_markers``,
``world_odometer``), bound when the loop is compiled.
"""
from __future__ import annotations

import numpy as np

from arbiter_core.kernels import jitable

from .kernels import noisy_ranges

# The slots of the robot state tuple R that the sensors use.
SLOTS, LASER_F, LASER_PLAN, BEARINGS, SECTORS, AHEAD, LASER_RNG, NOISE, NOISE_K, RANGES, METRICS = range(11)
SONAR_F, SONAR_BEARINGS, SONAR_OFFSETS, SONAR_RAYS, CAMERA_F, BLOBS, N_BLOBS, SIGHTINGS, TOTALS = range(11, 20)
# LASER_F: max range, noise sigma, offset x, offset y, noise on max (0/1).
# METRICS (per slot): Z_min, Z_av, index of Z_min, bearing of Z_max, bearing of Z_min.
ZMIN, ZAV, IMIN, ZMAX_BEARING, ZMIN_BEARING = range(5)
# CAMERA_F: horizontal fov (rad), max range, offset x, offset y, half fov, px per rad across, px per rad up, vfov.
HFOV, CAM_RANGE, CAM_X, CAM_Y, HALF, PX_H, PX_V, VFOV = range(8)
# The reading slots (SLOTS holds which of 0, 1 is before and which after); BLOB columns.
FRESH = 2
MARKER, BEARING, AREA, DISTANCE = range(4)


@jitable
def numpy_sum(a):
    """``a.sum()`` of a contiguous float64 array as numpy adds it: blocks of at most 128 summed
    eight lanes at a time, longer runs split in two (at a multiple of eight) and the halves'
    sums added. The split tree is walked with an explicit stack (numba cannot cache recursion)."""
    los, ns, phase = np.empty(64, np.int64), np.empty(64, np.int64), np.empty(64, np.int64)
    sums = np.empty(64)
    los[0], ns[0], phase[0] = 0, len(a), 0
    top, vals = 1, 0
    while top:
        lo, n = los[top - 1], ns[top - 1]
        half = n // 2 - (n // 2) % 8
        if n <= 128:
            sums[vals] = _block(a, lo, n)
            vals += 1
            top -= 1
        elif phase[top - 1] < 2:
            phase[top - 1] += 1
            first = phase[top - 1] == 1
            los[top], ns[top], phase[top] = (lo, half, 0) if first else (lo + half, n - half, 0)
            top += 1
        else:
            sums[vals - 2] = sums[vals - 2] + sums[vals - 1]
            vals -= 1
            top -= 1
    return sums[0]


@jitable
def _block(a, lo, n):
    """numpy's sum of a[lo:lo + n], n <= 128: eight running lanes, their tree, then the rest."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        r0, r1, r2, r3 = r0 + a[lo + i], r1 + a[lo + i + 1], r2 + a[lo + i + 2], r3 + a[lo + i + 3]
        r4, r5, r6, r7 = r4 + a[lo + i + 4], r5 + a[lo + i + 5], r6 + a[lo + i + 6], r7 + a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@jitable
def laser_read(R, W, slot):
    """:meth:`LaserSensor.read` into ``slot``: the scan, its noise (blocks of rows drawn from
    the sensors' generator as the sensor draws them), then the metrics :class:`LaserScan` keeps."""
    f, r = R[LASER_F], R[RANGES][slot]
    world_scan(W, R[LASER_PLAN], f[2], f[3], f[0], r)
    if f[1] > 0.0:
        block, kk = R[NOISE], R[NOISE_K]
        k = kk[0]
        if k >= block.shape[0]:
            fresh = R[LASER_RNG].normal(0.0, f[1], (block.shape[0], block.shape[1]))
            for a in range(block.shape[0]):
                for b in range(block.shape[1]):
                    block[a, b] = fresh[a, b]
            k = 0
        kk[0] = k + 1
        noisy_ranges(r, block[k], f[0], f[4] != 0.0, r)
    laser_metrics(R, slot)


@jitable
def laser_metrics(R, slot):
    """Z_min (the first minimum), Z_av (numpy's sum over n), the bearings of Z_min and of
    Z_max (the first maximum nearest straight ahead) of the ranges in ``slot``."""
    r, m, b, ahead = R[RANGES][slot], R[METRICS][slot], R[BEARINGS], R[AHEAD]
    imin = 0
    for i in range(1, len(r)):
        if r[i] < r[imin]:
            imin = i
    imax = ahead[0]
    for q in range(1, len(ahead)):
        if r[ahead[q]] > r[imax]:
            imax = ahead[q]
    m[ZMIN], m[ZAV], m[IMIN] = r[imin], numpy_sum(r) / len(r), imin
    m[ZMAX_BEARING], m[ZMIN_BEARING] = b[imax], b[imin]


@jitable
def sonar_eav(R, W):
    """E_av of the rear ring now (:class:`SonarScan`): each transducer's nearest return over
    its rays, clipped to [min range, max range], averaged as numpy sums."""
    f, bearings, rays = R[SONAR_F], R[SONAR_BEARINGS], R[SONAR_RAYS]
    raw = np.empty(len(bearings))
    world_cast_from(W, bearings, R[SONAR_OFFSETS], f[1], raw)
    n = len(bearings) // rays
    out = np.empty(n)
    for t in range(n):
        low = raw[t * rays]
        for q in range(1, rays):
            low = raw[t * rays + q] if raw[t * rays + q] < low else low
        low = f[0] if low < f[0] else low
        out[t] = f[1] if low > f[1] else low
    return numpy_sum(out) / n


@jitable
def _max(a, b):
    """Python's max(a, b)."""
    return b if b > a else a


@jitable
def _min(a, b):
    """Python's min(a, b)."""
    return b if b < a else a


@jitable
def camera_read(R, W, slot):
    """:meth:`BlobCamera.read` into ``slot``: the world's visible markers as blobs (marker,
    bearing, pixel area, distance), largest first (a stable sort, as the camera's)."""
    f, rows, blobs = R[CAMERA_F], R[SIGHTINGS], R[BLOBS][slot]
    n = world_markers(W, f[HFOV], f[CAM_RANGE], f[CAM_X], f[CAM_Y], rows)
    for q in range(n):
        bearing, width, height = rows[q, 1], rows[q, 3], rows[q, 4]
        lo = _max(bearing - width / 2, -f[HALF])
        hi = _min(bearing + width / 2, f[HALF])
        area = _max(0.0, hi - lo) * f[PX_H] * (_min(height, f[VFOV]) * f[PX_V])
        k = q
        while k > 0 and blobs[k - 1, AREA] < area:
            blobs[k] = blobs[k - 1]
            k -= 1
        blobs[k, MARKER], blobs[k, BEARING], blobs[k, AREA], blobs[k, DISTANCE] = rows[q, 0], bearing, area, rows[q, 2]
    R[N_BLOBS][slot] = n


@jitable
def odometry_read(R, W, slot):
    R[TOTALS][slot] = world_odometer(W)
