"""``arbiter node --robot R --arbiter A``: an arbiter as a live ROS 2 node (docs/ros2.md)."""
from __future__ import annotations

import argparse
import inspect
import math
import sys
from typing import Any, TextIO

from arbiter_core.errors import ArbiterInputError
from arbiter_core.registry import get_registry

from ..drive import parse_topics
from ..drive_command import add_arbiter_arguments, make_arbiter
from . import require_cyclonedds

NAME = "node"
HELP = ("run an arbiter as a ROS 2 node: the robot's topics in, /cmd_vel and /arbiter/state out "
        "(extra ros2-live)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", required=True, help="the registered robot whose sensor models, detector, "
                        "antibodies and reinforcer run (required; 'arbiter plugins' lists them)")
    add_arbiter_arguments(parser)
    parser.add_argument("--seed", type=int, default=0, help="seed of the arbiter's draws (default 0)")
    parser.add_argument("--topics", default=None, help="map the inputs to your topics: scan=/x,odom=/y,"
                        "markers=/z,sonar=/prefix (or sonar0=/a, ...) (default: /scan, /odom, /markers, /sonar/N)")
    parser.add_argument("--distro", default="humble", choices=("humble", "jazzy"),
                        help="the ROS 2 distribution whose message layouts to use (default humble; they "
                             "differ in sensor_msgs/msg/Range)")
    parser.add_argument("--use-sim-time", action="store_true",
                        help="run on the simulator's /clock instead of the wall clock")
    parser.add_argument("--noise", action="store_true",
                        help="add the sensor models' simulated noise to the robot's readings (default: none)")
    parser.add_argument("--dt", type=float, default=0.1, help="the command period (s; default 0.1, 10 Hz)")
    parser.add_argument("--wait", type=float, default=30.0,
                        help="seconds to wait for the robot's first messages before giving up (default 30)")
    parser.add_argument("--stale", type=float, default=2.0,
                        help="an input with no message for this long (s of the node's clock) stops the node "
                             "(default 2)")
    parser.add_argument("--time-limit", type=float, default=None,
                        help="stop after this many seconds of the node's clock (default: run until stopped)")
    parser.add_argument("--log", default=None, metavar="FILE",
                        help="also write each iteration's /arbiter/state JSON as one line of FILE (default: no log)")


def quiet_components(registry: Any, robot: str) -> dict[str, dict[str, Any]]:
    """``noise: 0`` for every sensor of ``robot`` that takes a ``noise`` parameter: real
    readings get no simulated noise."""
    out: dict[str, dict[str, Any]] = {}
    for name in registry.get("robot", robot).sensors:
        if "noise" in inspect.signature(registry.get("sensor", name)).parameters:
            out[name] = {"noise": 0.0}
    return out


def open_log(path: str) -> TextIO:
    """``--log FILE`` opened for writing, or a one-line error naming it."""
    try:
        return open(path, "w", encoding="utf-8")
    except OSError as exc:
        raise ArbiterInputError(f"--log {path}: cannot write it: {exc.strerror}") from None


def run(args: argparse.Namespace, host: Any) -> int:
    """Run the arbiter on the robot (extra ``ros2-live``) until SIGINT or SIGTERM (or
    ``--time-limit``), then send a zero command and leave the graph; exit 0. No robot on the
    domain within ``--wait``, a wrong message type or a bad option is one line and exit 2."""
    require_cyclonedds()
    from .graph import Graph
    from .node import NodeOptions, run_node
    from .stopping import Stopped, Stopper

    for flag, value in (("--dt", args.dt), ("--wait", args.wait), ("--stale", args.stale)):
        if not (value > 0 and math.isfinite(value)):
            raise ArbiterInputError(f"{flag}: expected a positive number of seconds, got {value!r}")
    registry = get_registry()
    arbiter = make_arbiter(args.arbiter, args.params)
    paratope = host.paratope(args.paratope)
    components = {} if args.noise else quiet_components(registry, args.robot)
    options = NodeOptions(use_sim_time=args.use_sim_time, dt=args.dt, wait=args.wait, stale=args.stale,
                          time_limit=math.inf if args.time_limit is None else args.time_limit,
                          topics=parse_topics(args.topics))
    log = open_log(args.log) if args.log else None
    with Stopper() as stopper:
        graph = Graph(distro=args.distro)
        try:
            done = run_node(graph, stopper, robot=args.robot, arbiter=arbiter, paratope=paratope, seed=args.seed,
                            components=components, registry=registry, options=options, log=log)
        except Stopped as stop:
            print(f"arbiter node: stopped by {stop.signal} before the robot answered", file=sys.stderr)
            return 0
        finally:
            graph.close()
            if log is not None:
                log.close()
    why = f"stopped by {done.stopped_by}" if done.stopped_by else "time limit reached"
    print(f"arbiter node: {why} after {done.iterations} iterations, {done.commands} commands on /cmd_vel "
          f"(ROS domain {graph.domain})", file=sys.stderr)
    return 0
