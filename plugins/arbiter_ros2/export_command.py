"""``arbiter export DIR RUN_ID -o run.mcap``: one recorded run as ROS 2 messages in MCAP (docs/ros2.md)."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .export import MISSING, default_output, export_run

NAME = "export"
HELP = "one recorded run of DIR as an MCAP file of ROS 2 messages (Foxglove)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", help="an output directory of 'arbiter run'")
    parser.add_argument("run_id", help="the run's id, or a unique prefix or substring of it")
    parser.add_argument("-o", "--out", "--output", dest="out", default=None, metavar="PATH",
                        help="the MCAP file (default: <run id>.mcap)")


def run(args: argparse.Namespace, host: Any) -> int:
    """Write the run's pose, laser, sonars, commands, maze and arbiter state as ROS 2 messages
    stamped in simulated time (extra ``ros2``)."""
    scene = host.load_run(args.dir, args.run_id)
    rid = scene.record["run_id"]
    out = Path(args.out) if args.out else default_output(rid)
    counts = export_run(scene, out)
    print(f"wrote {out}: run {rid}, {sum(counts.values())} messages on {len(counts)} topics "
          f"({counts.get('/scan', 0)} LaserScan); note: {MISSING}")
    return 0
