"""A TurtleBot3-style bag for the drive tests, written with rosbags: a 360-beam LaserScan over
[0, 2 pi) in frame base_scan (placed by /tf_static), range 0.12-3.5 m, no-return beams as
inf or 0 and some nan, /odom at 30 Hz, no sonar and no camera."""
from __future__ import annotations

import math

import numpy as np

from arbiter_ros2 import messages as m

from ros2_robot import write_rosbag2

#: The scene every scan shows, by beam (degrees counter-clockwise from ahead): an object to
#: the front right (310..320 deg, i.e. -50..-40), one beam of it nearer than range_min.
OBJECT = range(310, 321)


def scene_ranges() -> np.ndarray:
    r = np.where(np.arange(360) % 2 == 0, np.inf, 0.0)          # no return: inf, or the driver's 0
    r[::37] = np.nan                                            # no measurement
    r[list(OBJECT)] = 0.17
    r[315] = -np.inf                                            # nearer than range_min
    r[180] = 1.2                                                # a wall far behind
    return r


def tb3_log(duration: float = 20.0, *, speed: float = 0.05, order: str = "ccw", frame: str = "base_scan",
            gap: tuple[float, float] | None = None) -> list:
    """(t_ns, topic, type, message) of a Burger driving straight ahead at ``speed``. ``order``:
    ``ccw`` (angle_min 0, +1 deg), ``cw`` (the driver's chronological order: -1 deg) or
    ``upside-down`` (+1 deg, the laser mounted with its z axis down); ``gap``: seconds
    (from, to) without scans."""
    ccw = scene_ranges()
    flip = order == "upside-down"
    roll = math.pi if flip else 0.0
    mount = m.transform(0, "base_link", "base_scan", -0.032, 0.0, 0.0)
    mount["transform"]["translation"]["z"] = 0.172
    if flip:
        mount["transform"]["rotation"] = {"x": math.sin(roll / 2), "y": 0.0, "z": 0.0, "w": math.cos(roll / 2)}
    foot = m.transform(0, "base_footprint", "base_link", 0.0, 0.0, 0.0)
    log = [(0, "/tf_static", m.TYPES["/tf_static"], m.tf_message([foot, mount]))]
    for k in range(int(round(duration * 5)) + 1):
        t = int(round(k * 0.2e9))
        if gap and gap[0] < k * 0.2 < gap[1]:
            continue
        if order == "ccw":
            msg = m.laser_scan(t, ccw, angle_min=0.0, angle_increment=2 * math.pi / 360, range_max=3.5,
                               range_min=0.12, frame=frame)
            msg["angle_max"] = 2 * math.pi                       # as the LDS-01's driver publishes it
        else:
            mirrored = ccw[(-np.arange(360)) % 360]
            inc = -math.pi / 180 if order == "cw" else math.pi / 180
            msg = m.laser_scan(t, mirrored, angle_min=0.0, angle_increment=inc, range_max=3.5, range_min=0.12,
                               frame=frame)
        log.append((t, "/scan", m.TYPES["/scan"], msg))
    for k in range(int(round(duration * 30)) + 1):
        t = int(round(k * 1e9 / 30))
        log.append((t, "/odom", m.TYPES["/odom"], m.odometry(t, speed * k / 30, 0.0, 0.0, speed, 0.0)))
    return sorted(log, key=lambda e: e[0])


def write_tb3_bag(path, storage: str = "sqlite3", **kw) -> None:
    write_rosbag2(path, tb3_log(**kw), storage=storage)
