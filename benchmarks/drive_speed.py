"""Speed of ``arbiter drive`` on a 10-minute bag (the target: under 10 s).

Writes a TurtleBot3-style bag as an MCAP file of ROS 2 messages (/tf_static, a 360-beam
/scan at 5 Hz with inf, 0 and nan ranges, /odom at 30 Hz: 21,000 messages over 600 s), then
times ``drive_bag`` (read, check, index, 1200 iterations of the idiotypic arbiter) and
``write_decisions`` on it, median of ``repeats``. A Pioneer-style bag (181-beam /scan,
8 /sonar/N and /markers at 10 Hz: 66,000 messages) is timed the same way.

Prints one JSON line. Usage: python benchmarks/drive_speed.py [seconds] [repeats]
"""
from __future__ import annotations

import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def burger_bag(path: Path, seconds: float) -> int:
    from arbiter_ros2 import messages as m
    from arbiter_ros2.bags import McapOut

    r = np.where(np.arange(360) % 2 == 0, np.inf, 0.0)
    r[::37] = np.nan
    r[300:330] = 0.4
    with McapOut(path) as out:
        out.write("/tf_static", m.TYPES["/tf_static"], 0,
                  m.tf_message([m.transform(0, "base_link", "base_scan", -0.032, 0.0, 0.0)]))
        for k in range(int(seconds * 30) + 1):
            t = int(round(k * 1e9 / 30))
            if k % 6 == 0:
                scan = np.roll(r, k // 6 % 360)
                msg = m.laser_scan(t, scan, angle_min=0.0, angle_increment=2 * math.pi / 360, range_max=3.5,
                                   range_min=0.12, frame="base_scan")
                out.write("/scan", m.TYPES["/scan"], t, msg)
            x, th = 0.05 * k / 30, 0.1 * math.sin(k / 300)
            out.write("/odom", m.TYPES["/odom"], t, m.odometry(t, x, 0.0, th))
        return sum(out.counts.values())


def pioneer_bag(path: Path, seconds: float) -> int:
    from arbiter_ros2 import messages as m
    from arbiter_ros2.bags import McapOut

    with McapOut(path) as out:
        out.write("/tf_static", m.TYPES["/tf_static"], 0,
                  m.tf_message([m.transform(0, "base_link", "laser", 0.15, 0.0, 0.0)]))
        for k in range(int(seconds * 10) + 1):
            t = int(round(k * 1e8))
            ranges = 1.0 + 0.5 * np.sin(np.linspace(0, 3, 181) + k / 50)
            out.write("/scan", m.TYPES["/scan"], t, m.laser_scan(t, ranges, angle_min=-math.pi / 2,
                                                                 angle_max=math.pi / 2, range_max=8.0))
            for j in range(8):
                out.write(f"/sonar/{j}", m.TYPES["/sonar"], t, m.sonar_range(t, 2.0, frame=f"sonar_{j}",
                          field_of_view=0.5, min_range=0.1, max_range=5.0))
            out.write("/odom", m.TYPES["/odom"], t, m.odometry(t, 0.1 * k / 10, 0.0, 0.0))
            cubes = [m.sighting_marker(t, 0, 2.0, 0.3, 0.5, 0.5)] if k % 40 < 10 else []
            out.write("/markers", m.TYPES["/markers"], t, m.marker_array(cubes))
        return sum(out.counts.values())


def timed(path: Path, robot: str, repeats: int) -> dict:
    from arbiter_core.experiments.paratopes import load_builtin_paratope
    from arbiter_ros2.decisions import drive_bag, write_decisions

    P = load_builtin_paratope("D1")
    drives, writes, iterations = [], [], 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        d = drive_bag(path, robot=robot, arbiter="idiotypic", paratope=P)
        t1 = time.perf_counter()
        write_decisions(d, path.with_suffix(".out.mcap"))
        writes.append(time.perf_counter() - t1)
        drives.append(t1 - t0)
        iterations = len(d.records)
    return {"drive_s": round(statistics.median(drives), 3), "write_s": round(statistics.median(writes), 3),
            "total_s": round(statistics.median(drives) + statistics.median(writes), 3), "iterations": iterations}


def main() -> None:
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 600.0
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    with tempfile.TemporaryDirectory() as tmp:
        burger, pioneer = Path(tmp) / "burger.mcap", Path(tmp) / "pioneer.mcap"
        out = {"benchmark": "drive_speed", "bag_seconds": seconds, "repeats": repeats,
               "turtlebot3": {"messages": burger_bag(burger, seconds), **timed(burger, "turtlebot3", repeats)},
               "pioneer3dx": {"messages": pioneer_bag(pioneer, seconds), **timed(pioneer, "pioneer3dx", repeats)}}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
