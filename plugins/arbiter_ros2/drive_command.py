"""``arbiter drive BAG -o decisions.mcap``: detector, arbiter and reinforcer on a recorded
ROS 2 bag every 0.5 s of bag time (docs/ros2.md)."""
from __future__ import annotations

import argparse
import math
import sys
import warnings
from typing import Any

import yaml

from arbiter_core.errors import ArbiterInputError, one_line
from arbiter_core.registry import get_registry

from .bags import check_output
from .decisions import drive_bag, write_decisions
from .frames import BASE_FRAME
from .inputs import MAX_GAP, parse_topics

NAME = "drive"
HELP = ("run detector, arbiter and reinforcer on a recorded bag every 0.5 s of bag time; "
        "write the commands and the arbiter's state to MCAP")


def laser_pose(text: str) -> tuple[float, float, float]:
    """``X,Y,YAW_DEG`` as numbers (an argparse type)."""
    try:
        x, y, yaw = (float(v) for v in text.split(","))
    except ValueError:
        x = y = yaw = float("nan")
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise argparse.ArgumentTypeError(f"expected X,Y,YAW_DEG (finite m, m, degrees), got {text!r}")
    return x, y, yaw


def seconds(text: str) -> float:
    """A finite number of bag seconds (an argparse type)."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}")
    return value


def positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", help="an .mcap file or a rosbag2 directory")
    parser.add_argument("-o", "--out", "--output", dest="out", default=None, metavar="PATH",
                        help="the decisions' MCAP file (default: decisions.mcap)")
    parser.add_argument("--robot", required=True, help="the registered robot whose sensor models read the bag "
                        "(required; 'arbiter plugins' lists the robots)")
    add_arbiter_arguments(parser)
    parser.add_argument("--seed", type=int, default=0, help="seed of the arbiter's draws (and of the sensors' "
                        "noise with --noise) (default 0)")
    parser.add_argument("--topics", nargs="+", default=None, metavar="ROLE=TOPIC",
                        help="map the inputs to your topics, e.g. scan=/front_laser odom=/wheel_odom; ROLE=none "
                             "drives without an optional sensor (markers=none sonar=none); sonar=/prefix or "
                             "sonar0=/a ... (default: /scan, /odom, /markers, /sonar/N as the robot has them)")
    parser.add_argument("--start", type=seconds, default=None, help="bag seconds from the first input message to "
                        "start at (default: when every input has a message)")
    parser.add_argument("--end", type=seconds, default=None, help="bag seconds from the first input message to end "
                        "at (default: the last message every input has)")
    parser.add_argument("--max-gap", type=positive, default=MAX_GAP, metavar="SECONDS",
                        help=f"the longest gap in the scan, odometry or sonar bridged with its last message "
                             f"(default {MAX_GAP:g})")
    parser.add_argument("--skip-gaps", action="store_true",
                        help="leave longer gaps (and a --start/--end outside the bag) out with a warning instead "
                             "of refusing the bag")
    parser.add_argument("--laser-frame", default=None, metavar="FRAME",
                        help="the scan's frame, for its mount from /tf_static or /tf (default: its frame_id)")
    parser.add_argument("--laser-pose", type=laser_pose, default=None, metavar="X,Y,YAW_DEG",
                        help="the laser's pose on the robot, instead of TF (default: from TF)")
    parser.add_argument("--base-frame", default=BASE_FRAME, help=f"the robot's frame (default {BASE_FRAME})")
    parser.add_argument("--noise", action="store_true",
                        help="add the sensor models' simulated noise to the recorded data (default: none)")
    parser.add_argument("--no-resample", action="store_true",
                        help="refuse scans whose beams differ from the laser model's instead of resampling")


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


def add_arbiter_arguments(parser: argparse.ArgumentParser) -> None:
    """``--arbiter``, ``--params`` and ``--paratope``: what :func:`make_arbiter` and the host's
    ``paratope`` read, for every command that runs an arbiter on ROS 2 data."""
    parser.add_argument("--arbiter", default="idiotypic", help="a registered arbiter (default idiotypic)")
    parser.add_argument("--params", default=None, help="the arbiter's parameters as a YAML/JSON mapping, "
                                                       "e.g. '{b: 80, k1: 0.65, k2: 0.05}' (default: its own)")
    parser.add_argument("--paratope", default="D1", help="initial paratope: D1, D2, D3 or a CSV file (default D1)")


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
    (extra ``ros2``); bad input is one line, with nothing written (the output is checked
    before the drive, the notes follow the written file)."""
    out = check_output(args.out or "decisions.mcap")
    drive = drive_bag(args.bag, arbiter=make_arbiter(args.arbiter, args.params),
                      paratope=host.paratope(args.paratope), seed=args.seed, robot=args.robot,
                      topics=parse_topics(args.topics), start=args.start, end=args.end,
                      resample=not args.no_resample, max_gap=args.max_gap, skip_gaps=args.skip_gaps,
                      noise=args.noise, laser_pose=args.laser_pose, laser_frame=args.laser_frame,
                      base_frame=args.base_frame, warn=lambda msg: warnings.warn(msg, stacklevel=2))
    counts = write_decisions(drive, out)
    for note in drive.notes:
        print(f"arbiter drive: note: {note}", file=sys.stderr)
    windows = f" in {len(drive.windows)} windows" if len(drive.windows) > 1 else ""
    print(f"wrote {out}: {len(drive.records)} iterations ({drive.seconds:g} s of bag time{windows}), "
          f"{counts.get('/cmd_vel', 0)} Twist on /cmd_vel, {counts.get('/arbiter/state', 0)} states on /arbiter/state")
    return 0
