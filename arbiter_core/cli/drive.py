"""``arbiter drive BAG -o decisions.mcap``: detector, arbiter and reinforcer on a recorded
ROS 2 bag every 0.5 s of bag time (docs/ros2.md)."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import yaml

from arbiter_core.cli.options import add_out
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments.paratopes import load_builtin_paratope, read_matrix
from arbiter_core.ros2.decisions import drive_bag, write_decisions
from arbiter_core.ros2.drive import parse_topics

NAME = "drive"
HELP = ("run detector, arbiter and reinforcer on a recorded bag every 0.5 s of bag time; "
        "write the commands and the arbiter's state to MCAP")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", help="an .mcap file or a rosbag2 directory")
    add_out(parser, "the decisions' MCAP file", "decisions.mcap")
    parser.add_argument("--arbiter", default="idiotypic", help="a registered arbiter (default idiotypic)")
    parser.add_argument("--params", default=None, help="the arbiter's parameters as a YAML/JSON mapping, "
                                                       "e.g. '{b: 80, k1: 0.65, k2: 0.05}' (default: its own)")
    parser.add_argument("--paratope", default="D1", help="initial paratope: D1, D2, D3 or a CSV file (default D1)")
    parser.add_argument("--robot", default="pioneer3dx", help="the robot whose sensor models read the bag (default pioneer3dx)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensors' noise and the arbiter (default 0)")
    parser.add_argument("--topics", default=None, help="map the inputs to your topics: "
                        "scan=/x,odom=/y,markers=/z,sonar=/prefix (or sonar0=/a, ...) (default: /scan, /odom, "
                        "/markers, /sonar/N)")
    parser.add_argument("--start", type=float, default=None, help="bag seconds from the first input message to start at (default: when every input has a message)")
    parser.add_argument("--end", type=float, default=None, help="bag seconds from the first input message to end at (default: the last common message)")
    parser.add_argument("--no-resample", action="store_true",
                        help="refuse scans whose beams differ from the laser model's instead of interpolating")


def paratope(value: str) -> Any:
    """A built-in paratope by name, or a CSV file's matrix."""
    if value.lower().endswith((".csv", ".txt")):
        return read_matrix(Path(value))
    return load_builtin_paratope(value)


def arbiter_params(text: str | None) -> dict[str, Any]:
    """``--params`` as a mapping."""
    if not text:
        return {}
    value = yaml.safe_load(text)
    if not isinstance(value, dict):
        raise ArbiterInputError(f"--params: expected a mapping such as '{{b: 80}}', got {text!r}")
    return value


def run(args: argparse.Namespace) -> int:
    """Run the episode loop on a world made of the bag's messages and write its decisions
    (extra ``ros2``); bad input is one line, with nothing written."""
    drive = drive_bag(args.bag, arbiter=args.arbiter, params=arbiter_params(args.params),
                      paratope=paratope(args.paratope), seed=args.seed, robot=args.robot,
                      topics=parse_topics(args.topics), start=args.start, end=args.end,
                      resample=not args.no_resample)
    out = args.out or "decisions.mcap"
    counts = write_decisions(drive, out)
    print(f"wrote {out}: {len(drive.records)} iterations ({drive.world.time_limit:g} s of bag time), "
          f"{counts.get('/cmd_vel', 0)} Twist on /cmd_vel, {counts.get('/arbiter/state', 0)} states on /arbiter/state")
    return 0
