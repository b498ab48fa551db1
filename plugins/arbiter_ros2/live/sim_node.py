"""``arbiter sim-node WORLD``: a simulated world and robot as a ROS 2 robot.

Every step ``dt`` of simulated time it publishes ``/clock``, what the robot's sensor models
read (their noise included: ``/scan``, ``/sonar/N``, ``/markers``, as :mod:`.inputs` lists
them), ``/odom`` and ``/tf`` (odom -> base_link); ``/tf_static`` holds the sensors' mounts.
It drives the robot with the latest ``/cmd_vel`` (zero until one comes), paced at ``rate``
times real time (0: as fast as it can), or in lockstep: one ``/cmd_vel`` per step, the
step's messages published again every ``republish`` s while it waits. The world ends the run
(its last door crossed, or its time limit).
"""
from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..drive import laser_model, sighting_cube, sonar_model
from ..messages import (TYPES, laser_scan, marker, marker_array, odometry, seconds_ns, sighting_marker,
                        sonar_range, tf_message, transform)
from .dds_types import CLOCK_TYPE
from .graph import CLOCK, DEFAULT, SENSOR_DATA, STATIC, Graph
from .inputs import camera_model, robot_inputs
from .stopping import Stopped, Stopper

#: A DELETEALL marker opens every /markers array: it stamps an empty view and clears old cubes.
DELETE_ALL = 3


@dataclass
class SimRun:
    """What a simulator node did: the world's outcome and the pace it kept."""

    world: str
    robot: str
    steps: int
    time: float
    completed: bool
    doors_crossed: int
    n_doors: int
    pose: tuple[float, float, float]
    wall_seconds: float
    commands: int
    stopped_by: str = ""

    @property
    def real_time_factor(self) -> float:
        return self.time / self.wall_seconds if self.wall_seconds > 0 else math.inf

    def as_dict(self) -> dict[str, Any]:
        return {"world": self.world, "robot": self.robot, "steps": self.steps, "T": self.time,
                "completed": self.completed, "doors_crossed": self.doors_crossed, "n_doors": self.n_doors,
                "pose": list(self.pose), "wall_seconds": self.wall_seconds, "commands": self.commands,
                "real_time_factor": self.real_time_factor, "stopped_by": self.stopped_by}


class RobotPublisher:
    """The messages of one simulated robot at the current step, on its topics."""

    def __init__(self, graph: Graph, sim: Any, sensors: Mapping[str, Any]):
        self.sim, self.sensors = sim, sensors
        self.laser, self.sonar, self.camera = laser_model(sensors), sonar_model(sensors), camera_model(sensors)
        self.specs = {s.role: s for s in robot_inputs(sensors)}
        self._pub = {role: graph.publisher(s.topic, s.ros_type, DEFAULT if role == "odom" else SENSOR_DATA)
                     for role, s in self.specs.items()}
        self._clock = graph.publisher("/clock", CLOCK_TYPE, CLOCK)
        self._tf = graph.publisher("/tf", TYPES["/tf"], DEFAULT)
        self._static = graph.publisher("/tf_static", TYPES["/tf_static"], STATIC)
        self._last_pose = None

    def publish_static(self) -> None:
        """The sensors' mounts on ``/tf_static`` (base_link -> laser, sonar_N, camera)."""
        frames = [transform(0, "base_link", "laser", *self.laser.offset, 0.0)]
        if self.sonar is not None:
            frames += [transform(0, "base_link", f"sonar_{k}", x, y, float(b)) for k, ((x, y), b)
                       in enumerate(zip(self.sonar.positions, self.sonar.bearings))]
        if self.camera is not None:
            frames.append(transform(0, "base_link", "camera", *self.camera.offset, 0.0))
        self._static.publish(tf_message(frames))

    def read(self) -> dict[str, Any]:
        """The step's messages (role -> message dict), read now through the sensor models."""
        sim, t = self.sim, seconds_ns(self.sim.time)
        x, y, th = sim.pose
        v = omega = 0.0
        if self._last_pose is not None and sim.dt > 0:
            px, py, pth = self._last_pose
            v = math.hypot(x - px, y - py) / sim.dt
            omega = math.remainder(th - pth, 2 * math.pi) / sim.dt
        out = {"clock": {"clock": {"sec": t // 1_000_000_000, "nanosec": t % 1_000_000_000}},
               "odom": odometry(t, x, y, th, v, omega),
               "tf": tf_message([transform(t, "odom", "base_link", x, y, th)]),
               "scan": self._scan(t)}
        if self.camera is not None:
            out["markers"] = self._markers(t)
        if self.sonar is not None:
            for k, r in enumerate(self.sonar.read(sim).as_array()):
                out[f"sonar{k}"] = sonar_range(t, float(r), frame=f"sonar_{k}",
                                               field_of_view=math.radians(self.sonar.cone),
                                               min_range=self.sonar.min_range, max_range=self.sonar.max_range)
        return out

    def _scan(self, t: int) -> dict:
        laser = self.laser
        r = np.asarray(laser.read(self.sim).ranges, dtype=float)
        r = np.where(r >= laser.max_range, math.inf, r)       # REP 117: no return is +inf
        half = math.radians(laser.fov) / 2
        return laser_scan(t, r, angle_min=-half, angle_max=half, range_max=laser.max_range,
                          scan_time=float(self.sim.dt))

    def _markers(self, t: int) -> dict:
        c = self.camera
        seen = self.sim.visible_markers(math.radians(c.fov), c.max_range, offset=c.offset)
        cubes = [sighting_marker(t, *sighting_cube(s, c.offset)) for s in seen]
        return marker_array([marker(t, "base_link", "camera", 0, 0, action=DELETE_ALL), *cubes])

    def publish(self, messages: Mapping[str, Any]) -> None:
        """Sensor topics first, then ``/tf``, then ``/clock`` (a node on simulated time moves on)."""
        for role, pub in self._pub.items():
            pub.publish(messages[role])
        self._tf.publish(messages["tf"])
        self._clock.publish(messages["clock"])
        self._last_pose = self.sim.pose


class Commands:
    """``/cmd_vel`` as it arrives: the latest, and the unconsumed ones in order (lockstep)."""

    def __init__(self, graph: Graph):
        self._sub = graph.subscription("/cmd_vel", TYPES["/cmd_vel"], DEFAULT)
        self.latest = (0.0, 0.0)
        self.queue: deque[tuple[float, float]] = deque()
        self.count = 0

    def take(self) -> None:
        for msg in self._sub.take():
            self.latest = (float(msg.linear.x), float(msg.angular.z))
            self.queue.append(self.latest)
            self.count += 1


def run_sim_node(graph: Graph, stopper: Stopper, sim: Any, sensors: Mapping[str, Any], *, world: str, robot: str,
                 rate: float = 1.0, lockstep: bool = False, republish: float = 0.5) -> SimRun:
    """Step ``sim`` until it is done (or a stop signal), publishing every step (module docstring)."""
    robot_pub = RobotPublisher(graph, sim, sensors)
    commands = Commands(graph)
    robot_pub.publish_static()
    steps, stopped_by, t_start = 0, "", time.monotonic()

    def pump(seconds: float) -> None:
        graph.wait(seconds)
        commands.take()

    try:
        while True:
            messages = robot_pub.read()
            robot_pub.publish(messages)
            if sim.done:
                break
            if lockstep:
                while not stopper.wait_until(lambda: bool(commands.queue), pump, republish):
                    robot_pub.publish(messages)
                v, omega = commands.queue.popleft()
            else:
                if rate > 0:
                    stopper.pump_until(t_start + (steps + 1) * sim.dt / rate, pump)
                else:
                    commands.take()
                    stopper.check()
                v, omega = commands.latest
            sim.step(v, omega)
            steps += 1
    except Stopped as stop:
        stopped_by = stop.signal
    return SimRun(world, robot, steps, float(sim.time), bool(sim.completed), int(sim.doors_crossed),
                  int(sim.n_doors), tuple(float(v) for v in sim.pose), time.monotonic() - t_start,
                  commands.count, stopped_by)
