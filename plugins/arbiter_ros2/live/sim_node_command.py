"""``arbiter sim-node WORLD --robot R``: a simulated world and robot as a ROS 2 robot (docs/ros2.md)."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.registry import get_registry

from . import require_cyclonedds
from .node_command import quiet_components

NAME = "sim-node"
HELP = ("run a world of the simulator as a ROS 2 robot: /scan, /odom, /tf, /tf_static, /clock out, "
        "/cmd_vel in (extra ros2-live)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("world", help="a registered world (M1, M2, ...) or a world file")
    parser.add_argument("--robot", required=True, help="the registered robot to simulate (required)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensors' and the world's noise (default 0)")
    parser.add_argument("--no-noise", action="store_true", help="publish the sensors' readings without noise")
    pace = parser.add_mutually_exclusive_group()
    pace.add_argument("--rate", type=float, default=1.0,
                      help="simulated seconds per wall second (default 1: real time; 0: as fast as it can)")
    pace.add_argument("--lockstep", action="store_true",
                      help="step once per /cmd_vel received (a controller on --use-sim-time sets the pace)")
    parser.add_argument("--time-limit", type=float, default=None,
                        help="end the run after this many simulated seconds (default: the world's)")
    parser.add_argument("--distro", default="humble", choices=("humble", "jazzy"),
                        help="the ROS 2 distribution whose message layouts to use (default humble)")
    parser.add_argument("--result", default=None, metavar="FILE",
                        help="write the run's outcome (T, completed, doors, pose, real-time factor) as JSON (default: none)")


def run(args: argparse.Namespace, host: Any) -> int:
    """Publish the world's robot on the ROS 2 graph (extra ``ros2-live``) until the world ends
    the run (its last door crossed, or its time limit) or SIGINT/SIGTERM; print the outcome."""
    require_cyclonedds()
    from .graph import Graph
    from .sim_node import run_sim_node
    from .stopping import Stopper

    if not (args.rate >= 0 and math.isfinite(args.rate)):
        raise ArbiterInputError(f"--rate: expected a number >= 0, got {args.rate!r}")
    if args.result and not Path(args.result).resolve().parent.is_dir():
        raise ArbiterInputError(f"--result {args.result}: its directory does not exist")
    registry = get_registry()
    spec = registry.get("robot", args.robot)
    options = {"robot_radius": spec.radius}
    if args.time_limit is not None:
        options["time_limit"] = args.time_limit
    sim = registry.open_world(args.world, **options)
    components = quiet_components(registry, args.robot) if args.no_noise else {}
    sensors = {n: registry.create("sensor", n, **components.get(n, {})) for n in spec.sensors}
    world_ss, sensor_ss = np.random.SeedSequence(args.seed).spawn(2)
    sim.reset(seed=int(world_ss.generate_state(1)[0]))
    rng = np.random.default_rng(sensor_ss)
    for sensor in sensors.values():
        sensor.reset(rng)
    with Stopper() as stopper:
        graph = Graph(distro=args.distro)
        try:
            done = run_sim_node(graph, stopper, sim, sensors, world=args.world, robot=args.robot,
                                rate=args.rate, lockstep=args.lockstep)
        finally:
            graph.close()
    if args.result:
        write_json(Path(args.result), done.as_dict())
    end = f"stopped by {done.stopped_by}" if done.stopped_by else ("completed" if done.completed else "time limit")
    print(f"arbiter sim-node: {args.world} {end} at T={done.time:.1f} s ({done.doors_crossed} of {done.n_doors} "
          f"doors, {done.steps} steps, {done.commands} commands, real-time factor {done.real_time_factor:.1f})")
    return 0


def write_json(path: Path, value: Any) -> None:
    """``value`` as JSON at ``path``, through a temporary file renamed into place."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(value, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, path)
