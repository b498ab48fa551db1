"""Range scans of the maze simulator: hand-made geometry to 1e-9, and properties against
a brute-force ray-segment reference."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from arbiter_maze import raycast
from arbiter_maze.geometry import polygon_edges, rectangle, two_sided
from arbiter_maze.raycast import RayCaster

LASER = np.linspace(-math.pi / 2, math.pi / 2, 181)
SQUARE = np.array([[[-2, -2], [2, -2]], [[2, -2], [2, 2]], [[2, 2], [-2, 2]], [[-2, 2], [-2, -2]]], float)


def brute(segments: np.ndarray, ox: float, oy: float, angles: np.ndarray, R: float,
          interior: bool = False) -> np.ndarray:
    """First intersection of each ray with any segment (two-sided), by plain loops.
    ``interior``: only crossings strictly inside a segment count (no grazing a vertex)."""
    out = np.full(len(angles), R)
    for k, a in enumerate(angles):
        ux, uy = math.cos(a), math.sin(a)
        for (x1, y1), (x2, y2) in segments:
            ex, ey = x2 - x1, y2 - y1
            den = ux * ey - uy * ex
            if den == 0:
                continue
            ax, ay = x1 - ox, y1 - oy
            t = (ax * ey - ay * ex) / den
            lam = (ax * uy - ay * ux) / den
            lo, hi = (1e-6, 1 - 1e-6) if interior else (0.0, 1.0)
            if t > 0 and lo <= lam <= hi:
                out[k] = min(out[k], t)
    return out


def test_square_room_from_its_centre():
    rc = RayCaster(two_sided(SQUARE))
    b = np.array([0.0, math.pi / 2, math.pi, -math.pi / 2, math.pi / 4])
    r = rc.scan(0.0, 0.0, 0.0, b, 8.0)
    assert r == pytest.approx([2, 2, 2, 2, 2 * math.sqrt(2)], abs=1e-9)
    # a full 181-beam laser: the distance to the wall x = 2 is 2 / cos(bearing) (capped)
    r = rc.scan(0.0, 0.0, 0.0, LASER, 8.0)
    expect = np.minimum(2.0 / np.maximum(np.abs(np.cos(LASER)), 1e-300), 2.0 / np.maximum(np.abs(np.sin(LASER)), 1e-300))
    assert np.max(np.abs(r - np.minimum(expect, 8.0))) < 1e-9


def test_off_centre_and_turned():
    rc = RayCaster(two_sided(SQUARE))
    r = rc.scan(1.0, -0.5, math.pi / 2, LASER, 8.0)       # facing +y from (1, -0.5)
    i0 = 90                                                 # straight ahead: wall y = 2
    assert r[i0] == pytest.approx(2.5, abs=1e-9)
    assert r[0] == pytest.approx(1.0, abs=1e-9)             # bearing -90: to the right, wall x = 2
    assert r[-1] == pytest.approx(3.0, abs=1e-9)            # bearing +90: to the left, wall x = -2
    # 45 degrees left of ahead: direction (-1, 1)/sqrt2 hits x = -2 after 3*sqrt2 or y = 2 after 2.5*sqrt2
    assert r[135] == pytest.approx(2.5 * math.sqrt(2), abs=1e-9)


def test_max_range_and_empty_world():
    rc = RayCaster(two_sided(SQUARE))
    r = rc.scan(0.0, 0.0, 0.0, LASER, 1.5)
    assert np.all(r == 1.5)
    assert np.all(RayCaster(np.zeros((0, 2, 2))).scan(0, 0, 0, LASER, 8.0) == 8.0)


def test_obstacle_box_in_front():
    box = rectangle((3.0, 0.0), (1.0, 2.0))                 # faces x = 2.5
    rc = RayCaster(np.concatenate([two_sided(SQUARE * 3), polygon_edges(box)]))
    r = rc.scan(0.0, 0.0, 0.0, LASER, 8.0)
    assert r[90] == pytest.approx(2.5, abs=1e-9)
    # the ray towards the box's corner (2.5, 1) grazes it exactly
    b = math.atan2(1.0, 2.5)
    assert rc.scan(0.0, 0.0, 0.0, np.array([b, b + 1e-3, b - 1e-3]), 8.0)[2] == pytest.approx(
        2.5 / math.cos(b - 1e-3), abs=1e-9)
    # one-sided: from inside the box the box is invisible (the robot is never there)
    assert rc.scan(3.0, 0.0, 0.0, np.array([0.0]), 8.0)[0] == pytest.approx(3.0, abs=1e-9)


def test_a_ray_along_a_wall_reads_its_end():
    from arbiter_maze.geometry import end_caps
    wall = np.array([[[2.0, 0.0], [5.0, 0.0]]])              # an isolated wall on the x axis
    rc = RayCaster(np.concatenate([two_sided(wall), end_caps(wall, np.zeros((0, 2, 2)))]))
    assert rc.scan(0.0, 0.0, 0.0, LASER, 8.0)[90] == pytest.approx(2.0, abs=1e-9)
    assert rc.scan(7.0, 0.0, math.pi, LASER, 8.0)[90] == pytest.approx(2.0, abs=1e-9)
    assert rc.cast(0.0, 0.0, np.array([0.0]), 8.0)[0] == pytest.approx(2.0, abs=1e-9)
    assert RayCaster(two_sided(wall)).scan(0.0, 0.0, 0.0, LASER, 8.0)[90] == 8.0   # uncapped: end-on, unseen
    # a ray a hair beside the line misses
    assert rc.scan(0.0, 1e-6, 0.0, LASER, 8.0)[90] == 8.0


def test_bearing_order_and_shapes_are_kept():
    rc = RayCaster(two_sided(SQUARE))
    fwd = rc.scan(0.3, 0.2, 0.4, LASER, 8.0)
    rev = rc.scan(0.3, 0.2, 0.4, LASER[::-1], 8.0)
    assert np.array_equal(rev, fwd[::-1])
    shuffled = np.random.default_rng(0).permutation(LASER)
    dense = rc.scan(0.3, 0.2, 0.4, shuffled, 8.0)         # not evenly spaced: the dense path
    assert np.max(np.abs(dense - rc.scan(0.3, 0.2, 0.4, np.sort(shuffled), 8.0)[np.argsort(np.argsort(shuffled))])) < 1e-12
    grid = rc.scan(0.3, 0.2, 0.4, LASER[:180].reshape(12, 15), 8.0)
    assert grid.shape == (12, 15)
    wide = np.linspace(-math.pi, math.pi, 361)[:-1]        # 360 degrees: the dense path
    assert np.max(np.abs(rc.scan(0.3, 0.2, 0.4, wide, 8.0) - brute(SQUARE, 0.3, 0.2, wide + 0.4, 8.0))) < 1e-9


# -- properties ---------------------------------------------------------------------------

coord = st.floats(-6, 6, allow_nan=False, allow_infinity=False)
segment = st.tuples(coord, coord, coord, coord).filter(lambda s: math.hypot(s[2] - s[0], s[3] - s[1]) > 1e-3)


@st.composite
def scenes(draw):
    segs = np.array(draw(st.lists(segment, min_size=1, max_size=25)), float).reshape(-1, 2, 2)
    ox, oy = draw(coord), draw(coord)
    # a scan starts off every segment (in the simulator: inside the robot's free disc), and,
    # here, off every segment's line: a ray along a line through the origin grazes the
    # segment end-on, where the answer hinges on rounding (the simulator caps free wall
    # ends for that case; see test_a_ray_along_a_wall_reads_its_end)
    assume(_on_some_segment(np.array([[ox, oy]]), segs) > 1e-6)
    e = segs[:, 1] - segs[:, 0]
    # no degenerate segment: a world refuses walls shorter than 1e-12 m, and an edge 1e-30 m
    # long has no direction to cast against
    assume(np.hypot(e[:, 0], e[:, 1]).min() > 1e-9)
    line = np.abs(e[:, 0] * (oy - segs[:, 0, 1]) - e[:, 1] * (ox - segs[:, 0, 0])) / np.hypot(e[:, 0], e[:, 1])
    assume(line.min() > 1e-6)
    heading = draw(st.floats(-4, 4))
    n = draw(st.sampled_from([16, 31, 181]))
    span = draw(st.floats(0.1, math.pi))
    centre = draw(st.floats(-1, 1))
    R = draw(st.floats(0.5, 12))
    return segs, ox, oy, heading, centre + np.linspace(-span / 2, span / 2, n), R


def _on_some_segment(p: np.ndarray, segs: np.ndarray) -> float:
    a, b = segs[:, 0], segs[:, 1]
    e = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, e) / np.einsum("ij,ij->i", e, e), 0, 1)
    return float(np.min(np.hypot(*(a + t[:, None] * e - p).T)))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes(), st.booleans())
def test_scan_properties(scene, cull):
    segs, ox, oy, heading, bearings, R = scene
    old = raycast.CULL_ABOVE
    raycast.CULL_ABOVE = 0 if cull else old            # both branches of the fast path
    try:
        rc = RayCaster(two_sided(segs))
        r = rc.scan(ox, oy, heading, bearings, R)
    finally:
        raycast.CULL_ABOVE = old
    assert r.shape == bearings.shape
    assert np.all(r <= R) and np.all(r >= 0)            # never beyond the max range
    angles = heading + bearings
    hits = r < R
    for k in np.flatnonzero(hits):                      # every hit lies on some segment
        p = np.array([ox + r[k] * math.cos(angles[k]), oy + r[k] * math.sin(angles[k])])
        assert _on_some_segment(p[None], segs) < 1e-9 * max(1.0, r[k])
    # no ray passes through a wall: nothing is crossed (strictly inside) before the reading
    first = brute(segs, ox, oy, angles, R, interior=True)
    assert np.all(r <= first + 1e-9)
    # and, for rays that pass no vertex within 1e-7 m, the reading is exactly the first
    # crossing (rays through a vertex count as hits; see raycast.EPS_BEAM)
    exact = brute(segs, ox, oy, angles, R)
    ends = segs.reshape(-1, 2) - (ox, oy)
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    along = u @ ends.T
    beside = np.abs(u[:, :1] * ends[:, 1] - u[:, 1:] * ends[:, 0])
    clean = ~np.any((along > 0) & (beside < 1e-7), axis=1)
    assert np.all(np.abs(r - exact)[clean] < 1e-9)


@settings(max_examples=60, deadline=None)
@given(scenes())
def test_dense_cast_matches_reference(scene):
    segs, ox, oy, heading, bearings, R = scene
    rc = RayCaster(two_sided(segs))
    angles = heading + bearings[::5]
    exact = brute(segs, ox, oy, angles, R)
    # rays through a vertex count as hits (raycast.EPS_BEAM), where the reference's answer
    # hinges on rounding: compare the rays that pass no vertex within 1e-7 m, as above
    ends = segs.reshape(-1, 2) - (ox, oy)
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    clean = ~np.any((u @ ends.T > 0) & (np.abs(u[:, :1] * ends[:, 1] - u[:, 1:] * ends[:, 0]) < 1e-7), axis=1)
    assert np.all(np.abs(rc.cast(ox, oy, angles, R) - exact)[clean] < 1e-9)
    per_ray = rc.cast_from(np.full(len(angles), complex(ox, oy)), angles, R)
    assert np.all(np.abs(per_ray - exact)[clean] < 1e-9)
