"""What every robot's compiled part (:mod:`arbiter_core.fused`) shares: the layout of its state,
and the readings of its camera, its odometry and its laser's metrics.

A robot's state is ``R`` = (float heap, int heap, bool heap, the sensors' generator, what its
laser read needs of the world) (:class:`arbiter_core.fused.Heaps`). The constants below name
the heaps' scalars and the header slots that hold each array's offset that every robot uses; a
robot's own scalars and slots follow them, from :data:`N_FLOATS` and :data:`N_INTS`. Reading
slot ``before`` and ``after`` (``R``'s int heap says which of 0 and 1 is which; they swap each
iteration) hold the readings before and after an iteration, slot :data:`FRESH` those an
antibody takes during one.

Each read does what the sensor's :meth:`read` and its reading's metrics do, in the same order
of operations. The world is asked through the world part's functions (``world_markers``,
``world_odometer``, and what a robot's laser read calls), bound when the loop is compiled.
"""
from __future__ import annotations

import numpy as np

from ..fused import fview, iview
from ..kernels import jitable

# The float heap's scalars: laser, camera, detector, reinforcer.
L_RANGE, L_OFFX, L_OFFY = range(3)
HFOV, CAM_RANGE, CAM_X, CAM_Y, HALF, PX_H, PX_V, VFOV = range(3, 11)
OBJECT_D, ZAV_T, STALL_D, BLOCKED_D, FIRST_STALLED, PREV, LAST_MOVED = range(11, 18)
SUCCESS, FAILURE, FACTOR, FAILS = range(18, 22)
N_FLOATS = 22
# The int heap's scalars (HAS_REAR, HAS_CAMERA: the detector reads a rear E_av, a camera;
# CAMERA_ON: the robot has its camera), then the offset slots of the arrays.
BEFORE, AFTER, HAS_REAR, HAS_CAMERA, CAMERA_ON, DOMINANT, N, K, N_AB, N_AG = range(10)
N_BLOBS = 10                                      # three slots: the blob counts of reading slots 0, 1, 2
BEARINGS, RANGES, METRICS, BLOBS, SIGHTINGS, AB_F, RULE_OPTS = range(13, 20)
SECTORS, AHEAD, GROUP, PRIO, KIND, RULE, PRESENTING, REVERSE = range(20, 28)
N_INTS = 28
# METRICS columns (per reading slot); BLOBS columns; the fresh reading's slot.
ZMIN, ZAV, IMIN, ZMAX_BEARING, ZMIN_BEARING, TOTAL = range(6)
MARKER, BEARING, AREA, DISTANCE = range(4)
FRESH = 2


@jitable
def metrics(R):
    """The metrics of the three reading slots (3 x 6)."""
    return fview(R, METRICS, 18).reshape(3, 6)


@jitable
def blobs(R):
    """The blobs of the three reading slots (3 x K x 4), largest first."""
    K_ = R[1][K]
    return fview(R, BLOBS, 12 * K_).reshape(3, K_, 4)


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
def laser_metrics(R, slot):
    """Z_min (the first minimum), Z_av (numpy's sum over n), the bearings of Z_min and of
    Z_max (the first maximum nearest straight ahead) of the ranges in ``slot``."""
    n = R[1][N]
    r, m = fview(R, RANGES, 3 * n).reshape(3, n)[slot], metrics(R)[slot]
    b, ahead = fview(R, BEARINGS, n), iview(R, AHEAD, n)
    imin = 0
    for q in range(1, n):
        if r[q] < r[imin]:
            imin = q
    imax = ahead[0]
    for q in range(1, n):
        if r[ahead[q]] > r[imax]:
            imax = ahead[q]
    m[ZMIN], m[ZAV], m[IMIN] = r[imin], numpy_sum(r) / n, imin
    m[ZMAX_BEARING], m[ZMIN_BEARING] = b[imax], b[imin]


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
    bearing, pixel area, distance), largest first (a stable sort, as the camera's); none
    for a robot without its camera."""
    f, K_ = R[0], R[1][K]
    if not R[1][CAMERA_ON]:
        R[1][N_BLOBS + slot] = 0
        return
    rows, out = fview(R, SIGHTINGS, 5 * K_).reshape(K_, 5), blobs(R)[slot]
    n = world_markers(W, f[HFOV], f[CAM_RANGE], f[CAM_X], f[CAM_Y], rows)
    for q in range(n):
        bearing, width, height = rows[q, 1], rows[q, 3], rows[q, 4]
        lo = _max(bearing - width / 2, -f[HALF])
        hi = _min(bearing + width / 2, f[HALF])
        area = _max(0.0, hi - lo) * f[PX_H] * (_min(height, f[VFOV]) * f[PX_V])
        k = q
        while k > 0 and out[k - 1, AREA] < area:
            for c in range(4):
                out[k, c] = out[k - 1, c]
            k -= 1
        out[k, MARKER], out[k, BEARING], out[k, AREA], out[k, DISTANCE] = rows[q, 0], bearing, area, rows[q, 2]
    R[1][N_BLOBS + slot] = n


@jitable
def odometry_read(R, W, slot):
    metrics(R)[slot, TOTAL] = world_odometer(W)
