"""``arbiter export`` and ``arbiter drive``: ROS 2 messages out of a results directory and
into the closed loop (extra ``ros2``).

    arbiter export DIR RUN_ID [-o run.mcap]
    arbiter drive BAG -o decisions.mcap [--arbiter NAME] [--params JSON|YAML] [--paratope D1|FILE.csv]
                  [--seed N] [--topics scan=/x,odom=/y,...] [--start S] [--end S] [--no-resample]
"""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import yaml

from .errors import ArbiterInputError


def add_commands(sub: Any) -> None:
    """Add the two subcommands to the ``arbiter`` parser's subparsers."""
    s = sub.add_parser("export", help="one recorded run of DIR as an MCAP file of ROS 2 messages (Foxglove)")
    s.add_argument("dir", help="an output directory of 'arbiter run'")
    s.add_argument("run_id", help="the run's id, or a unique prefix or substring of it")
    s.add_argument("-o", "--output", default=None, help="the MCAP file (default: <run id>.mcap)")
    s.set_defaults(func=cmd_export)

    s = sub.add_parser("drive", help="run detector, arbiter and reinforcer on a recorded bag every 0.5 s of "
                                     "bag time; write the commands and the arbiter's state to MCAP")
    s.add_argument("bag", help="an .mcap file or a rosbag2 directory")
    s.add_argument("-o", "--output", required=True, help="the decisions' MCAP file")
    s.add_argument("--arbiter", default="idiotypic", help="a registered arbiter (default idiotypic)")
    s.add_argument("--params", default=None, help="the arbiter's parameters as a YAML/JSON mapping, "
                                                   "e.g. '{b: 80, k1: 0.65, k2: 0.05}'")
    s.add_argument("--paratope", default="D1", help="initial paratope: D1, D2, D3 or a CSV file (default D1)")
    s.add_argument("--robot", default="pioneer3dx", help="the robot whose sensor models read the bag")
    s.add_argument("--seed", type=int, default=0, help="seed of the sensors' noise and the arbiter (default 0)")
    s.add_argument("--topics", default=None,
                   help="map the inputs to your topics: scan=/x,odom=/y,markers=/z,sonar=/prefix (or sonar0=/a, ...)")
    s.add_argument("--start", type=float, default=None, help="bag seconds from the first input message to start at")
    s.add_argument("--end", type=float, default=None, help="bag seconds from the first input message to end at")
    s.add_argument("--no-resample", action="store_true",
                   help="refuse scans whose beams differ from the laser model's instead of interpolating")
    s.set_defaults(func=cmd_drive)


def cmd_export(args: argparse.Namespace) -> int:
    from .export_mcap import MISSING, default_output, export_run
    from .report import load_output
    from .scene import find_run

    _, records = load_output(args.dir)
    rid = find_run(records, args.run_id, f"{Path(args.dir) / 'runs.jsonl'}: ")["run_id"]
    out = Path(args.output) if args.output else default_output(rid)
    counts = export_run(args.dir, rid, out)
    print(f"wrote {out}: run {rid}, {sum(counts.values())} messages on {len(counts)} topics "
          f"({counts.get('/scan', 0)} LaserScan); note: {MISSING}")
    return 0


def _paratope(value: str) -> Any:
    from .config import load_builtin_paratope, read_matrix

    if value.lower().endswith((".csv", ".txt")):
        return read_matrix(Path(value))
    return load_builtin_paratope(value)


def _params(text: str | None) -> dict[str, Any]:
    if not text:
        return {}
    value = yaml.safe_load(text)
    if not isinstance(value, dict):
        raise ArbiterInputError(f"--params: expected a mapping such as '{{b: 80}}', got {text!r}")
    return value


def cmd_drive(args: argparse.Namespace) -> int:
    from .ros2.decisions import drive_bag, write_decisions
    from .ros2.drive import parse_topics

    drive = drive_bag(args.bag, arbiter=args.arbiter, params=_params(args.params), paratope=_paratope(args.paratope),
                      seed=args.seed, robot=args.robot, topics=parse_topics(args.topics),
                      start=args.start, end=args.end, resample=not args.no_resample)
    counts = write_decisions(drive, args.output)
    print(f"wrote {args.output}: {len(drive.records)} iterations ({drive.world.time_limit:g} s of bag time), "
          f"{counts.get('/cmd_vel', 0)} Twist on /cmd_vel, {counts.get('/arbiter/state', 0)} states on /arbiter/state")
    return 0
