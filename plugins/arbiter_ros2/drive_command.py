"""``arbiter drive BAG -o decisions.mcap``: detector, arbiter and reinforcer on a recorded
ROS 2 bag every 0.5 s of bag time (docs/ros2.md)."""
from __future__ import annotations

import argparse
from typing import Any

import yaml

from arbiter_core.errors import ArbiterInputError, one_line
from arbiter_core.registry import get_registry

from .decisions import drive_bag, write_decisions
from .drive import parse_topics

NAME = "drive"
HELP = ("run detector, arbiter and reinforcer on a recorded bag every 0.5 s of bag time; "
        "write the commands and the arbiter's state to MCAP")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", help="an .mcap file or a rosbag2 directory")
    parser.add_argument("-o", "--out", "--output", dest="out", default=None, metavar="PATH",
                        help="the decisions' MCAP file (default: decisions.mcap)")
    parser.add_argument("--arbiter", default="idiotypic", help="a registered arbiter (default idiotypic)")
    parser.add_argument("--params", default=None, help="the arbiter's parameters as a YAML/JSON mapping, "
                                                       "e.g. '{b: 80, k1: 0.65, k2: 0.05}' (default: its own)")
    parser.add_argument("--paratope", default="D1", help="initial paratope: D1, D2, D3 or a CSV file (default D1)")
    parser.add_argument("--robot", required=True, help="the registered robot whose sensor models read the bag "
                        "(required; 'arbiter plugins' lists the robots)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensors' noise and the arbiter (default 0)")
    parser.add_argument("--topics", default=None, help="map the inputs to your topics: "
                        "scan=/x,odom=/y,markers=/z,sonar=/prefix (or sonar0=/a, ...) (default: /scan, /odom, "
                        "/markers, /sonar/N)")
    parser.add_argument("--start", type=float, default=None, help="bag seconds from the first input message to start at (default: when every input has a message)")
    parser.add_argument("--end", type=float, default=None, help="bag seconds from the first input message to end at (default: the last common message)")
    parser.add_argument("--no-resample", action="store_true",
                        help="refuse scans whose beams differ from the laser model's instead of interpolating")


def arbiter_params(text: str | None) -> dict[str, Any]:
    """``--params`` as a mapping."""
    if not text:
        return {}
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ArbiterInputError(f"--params: expected a YAML mapping such as '{{b: 80}}', got {text!r} "
                                f"({one_line(exc)})") from None
    if not isinstance(value, dict):
        raise ArbiterInputError(f"--params: expected a mapping such as '{{b: 80}}', got {text!r}")
    return value


def make_arbiter(name: str, text: str | None) -> Any:
    """The arbiter ``name`` with ``--params``; a parameter it refuses is an error naming ``--params``."""
    registry = get_registry()
    registry.get("arbiter", name)
    params = arbiter_params(text)
    try:
        return registry.create("arbiter", name, **params)
    except ArbiterInputError as exc:
        raise ArbiterInputError(f"--params {text!r}: {one_line(exc)}") from None


def run(args: argparse.Namespace, host: Any) -> int:
    """Run the episode loop on a world made of the bag's messages and write its decisions
    (extra ``ros2``); bad input is one line, with nothing written."""
    drive = drive_bag(args.bag, arbiter=make_arbiter(args.arbiter, args.params),
                      paratope=host.paratope(args.paratope), seed=args.seed, robot=args.robot,
                      topics=parse_topics(args.topics), start=args.start, end=args.end,
                      resample=not args.no_resample)
    out = args.out or "decisions.mcap"
    counts = write_decisions(drive, out)
    print(f"wrote {out}: {len(drive.records)} iterations ({drive.world.time_limit:g} s of bag time), "
          f"{counts.get('/cmd_vel', 0)} Twist on /cmd_vel, {counts.get('/arbiter/state', 0)} states on /arbiter/state")
    return 0
