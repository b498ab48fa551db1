"""``arbiter node``: the episode loop as a ROS 2 node on a live robot (or a simulator).

Every ``delta`` (0.5 s) of the node's clock the robot's detector presents antigens from the
latest messages on its input topics (:mod:`.inputs`), the arbiter selects an antibody, whose
commands go out on ``/cmd_vel`` every ``dt`` (0.1 s), and ``delta`` later the reinforcer scores
the result and P is reinforced (Eq. 14): :class:`~arbiter_core.episode.Episode` itself, on a
:class:`~.inputs.LiveWorld`. Each iteration's decision goes out on ``/arbiter/state``.

The clock is the wall clock, or with ``use_sim_time`` the simulator's ``/clock``. On simulated
time a step ends once the clock has reached it and every input has the message due by then
(going by its period; at most ``sync_timeout`` s of waiting), so a simulator stepping in
lockstep with the node sees exactly the closed loop's decisions.
"""
from __future__ import annotations

import copy
import json
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, TextIO

import numpy as np

from arbiter_core.episode import Episode
from arbiter_core.errors import ArbiterInputError, RunError
from arbiter_core.immune import strength_of_match

from ..decisions import state_payload
from ..drive import laser_model, sonar_model
from ..messages import TYPES, state_message, twist
from .dds_types import CLOCK_TYPE
from .graph import CLOCK, DEFAULT, SENSOR_DATA, Graph
from .inputs import LiveInputs, LiveSeries, LiveWorld, converters, robot_inputs
from .stopping import Stopped, Stopper


#: ``/clock`` going back by more than this (ns) is a reset of the simulator, not reordering.
CLOCK_JUMP_NS = 1_000_000_000


@dataclass
class NodeOptions:
    """How the node runs (the command line's options)."""

    use_sim_time: bool = False
    dt: float = 0.1
    wait: float = 30.0           # s of wall time to wait for the robot's first messages
    stale: float = 2.0           # s of the node's clock after which an input is stale
    sync_timeout: float = 1.0    # s of wall time to wait for a due message on simulated time
    time_limit: float = math.inf  # s of the node's clock, then it stops
    topics: Mapping[str, str] = field(default_factory=dict)


def message_stamp(msg: Any) -> int | None:
    """The header stamp of a message (ns), or of a MarkerArray's first marker; None without one."""
    header = getattr(msg, "header", None)
    if header is None:
        markers = getattr(msg, "markers", None)
        header = markers[0].header if markers else None
    if header is None:
        return None
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


class RobotLink:
    """The node's side of the robot: its input subscriptions, their latest values, the clock."""

    def __init__(self, graph: Graph, stopper: Stopper, sensors: Mapping[str, Any], options: NodeOptions):
        self.graph, self.stopper, self.options = graph, stopper, options
        self.specs = robot_inputs(sensors, options.topics)
        convert = converters(sensors, self.specs)
        self.series = {s.role: LiveSeries(s) for s in self.specs}
        self._subs = [(s.role, graph.subscription(s.topic, s.ros_type, SENSOR_DATA), convert[s.role])
                      for s in self.specs]
        self._clock = graph.subscription("/clock", CLOCK_TYPE, CLOCK) if options.use_sim_time else None
        self.clock_ns: int | None = None

    def now_ns(self) -> int | None:
        """The node's clock: the latest ``/clock``, or the wall clock."""
        return self.clock_ns if self._clock is not None else time.time_ns()

    def pump(self, seconds: float) -> None:
        """Wait up to ``seconds`` for messages and file what arrived."""
        self.graph.wait(seconds)
        if self._clock is not None:
            for msg in self._clock.take():
                t = int(msg.clock.sec) * 1_000_000_000 + int(msg.clock.nanosec)
                if self.clock_ns is not None and t < self.clock_ns - CLOCK_JUMP_NS:
                    raise RunError(f"/clock went back from {self.clock_ns / 1e9:.3f} s to {t / 1e9:.3f} s "
                                   f"(the simulator was reset?); start the node again for a new episode")
                self.clock_ns = t if self.clock_ns is None else max(self.clock_ns, t)
        for role, sub, convert in self._subs:
            for msg in sub.take():
                self._file(role, msg, convert)

    def _file(self, role: str, msg: Any, convert: Callable[[Any], Any]) -> None:
        """Keep a message under its stamp (on wall time: its arrival); an older one than the
        latest is dropped before it is converted (the odometer adds up poses in order)."""
        t = message_stamp(msg) if self._clock is not None else time.time_ns()
        if t is None:
            t = self.clock_ns if self.clock_ns is not None else 0
        series = self.series[role]
        if series.last_ns is None or t >= series.last_ns:
            series.add(t, convert(msg))

    @property
    def ready(self) -> bool:
        return all(s.times for s in self.series.values()) and self.now_ns() is not None

    def wait_for_robot(self) -> None:
        """Until every input has a message; a wrong type on an input topic, or nothing within
        ``wait`` seconds, is an :class:`ArbiterInputError` naming what is missing."""
        end = time.monotonic() + self.options.wait
        while not self.ready:
            self.check_types()
            if time.monotonic() >= end:
                raise ArbiterInputError(self._nothing_message())
            self.stopper.check()
            self.pump(0.05)

    def check_types(self) -> None:
        seen = self.graph.publications()
        for s in self.specs:
            wrong = sorted(seen.get(s.topic, set()) - {s.ros_type})
            if wrong and not self.series[s.role].times:
                raise ArbiterInputError(f"{s.topic} is published as {wrong[0]}; the {s.role} input expects "
                                        f"{s.ros_type} (map another topic with --topics {s.role}=/topic)")

    def _nothing_message(self) -> str:
        seen = self.graph.publications()
        missing = [s for s in self.specs if not self.series[s.role].times]
        names = [f"{s.topic} ({s.ros_type})" for s in missing]
        if self._clock is not None and self.clock_ns is None:
            names.append("/clock (rosgraph_msgs/msg/Clock; leave out --use-sim-time on wall time)")
        unmatched = [s.topic for s in missing if s.ros_type in seen.get(s.topic, ())]
        hint = (f"; {', '.join(unmatched)} {'is' if len(unmatched) == 1 else 'are'} published as that type but "
                f"nothing matched (another distribution's layout, --distro?)" if unmatched else "")
        others = ", ".join(f"{t} ({', '.join(sorted(ty))})" for t, ty in sorted(seen.items())) or "none"
        return (f"no robot on ROS domain {self.graph.domain} after {self.options.wait:g} s: nothing on "
                f"{', '.join(names)}{hint}; topics published there: {others}")

    def advance(self, target_ns: int) -> int:
        """Block until the clock reaches ``target_ns`` with the inputs due by then; the new time."""
        stopper = self.stopper
        if self._clock is None:
            stopper.pump_until(time.monotonic() + (target_ns - time.time_ns()) / 1e9, self.pump)
            self.pump(0.0)                     # behind time (a long step): still take what came
            now = max(target_ns, time.time_ns())
        else:
            stopper.wait_until(lambda: self.clock_ns >= target_ns, self.pump, None)
            now = self.clock_ns
            stopper.wait_until(lambda: not any(s.due(now) for s in self.series.values()), self.pump,
                               self.options.sync_timeout)
        self.check_stale(now)
        return now

    def check_stale(self, now: int) -> None:
        limit = int(self.options.stale * 1e9)
        for s in self.series.values():
            age = now - s.last_ns
            if age > limit:
                raise RunError(f"{s.spec.topic}: no message for {age / 1e9:.1f} s of "
                               f"{'simulated' if self._clock is not None else 'wall'} time (limit "
                               f"{self.options.stale:g} s, --stale)")


@dataclass(frozen=True)
class Names:
    """The antibodies' and antigens' names, as :func:`~arbiter_ros2.decisions.state_payload` reads them."""

    antibodies: tuple[str, ...]
    antigens: tuple[str, ...]


@dataclass
class NodeRun:
    """What a node did before it stopped."""

    iterations: int = 0
    commands: int = 0
    stopped_by: str = ""


def warm_up(episode: Episode) -> None:
    """Run the first-call work of an iteration (loading compiled kernels: seconds, once per
    process) on copies, so that the robot's first iteration is not late."""
    if episode.network is None or episode.arbiter is None:
        return
    network = copy.deepcopy(episode.network)
    strength_of_match(network.paratope, episode.presentation)
    copy.deepcopy(episode.arbiter).select(network, episode.presentation, np.random.default_rng(0))


def run_node(graph: Graph, stopper: Stopper, *, robot: str, arbiter: Any, paratope: Any, seed: int,
             components: Mapping[str, Mapping[str, Any]], registry: Any, options: NodeOptions,
             log: TextIO | None = None) -> NodeRun:
    """Run the arbiter on the robot until stopped (or ``time_limit``); always ends with a zero command."""
    spec = registry.get("robot", robot)
    sensors = {n: registry.create("sensor", n, **dict(components.get(n) or {})) for n in spec.sensors}
    link = RobotLink(graph, stopper, sensors, options)
    cmd = graph.publisher("/cmd_vel", TYPES["/cmd_vel"], DEFAULT)
    state = graph.publisher("/arbiter/state", TYPES["/arbiter/state"], DEFAULT)
    run = NodeRun()
    link.wait_for_robot()

    def on_command(t_ns: int, v: float, omega: float) -> None:
        cmd.publish(twist(v, omega))
        run.commands += 1

    laser, sonar = laser_model(sensors), sonar_model(sensors)
    world = LiveWorld(LiveInputs(link.series), laser_offset=laser.offset,
                      sonar_positions=() if sonar is None else sonar.positions, dt=options.dt,
                      on_command=on_command, advance=link.advance, clock=link.now_ns,
                      time_limit=options.time_limit)
    try:
        def episode_now() -> Episode:
            return Episode(world, arbiter, paratope, seed, robot=robot, components=components,
                           registry=registry, notify=False, record_trace=False)

        warm_up(episode_now())
        link.pump(0.0)
        episode = episode_now()               # starts now, on fresh readings
        names = Names(episode.info.antibodies, episode.info.antigens)
        while not world.done:
            record = episode.step()
            payload = state_payload(names, record)
            state.publish(state_message(payload))
            if log is not None:
                log.write(json.dumps(payload, sort_keys=True) + "\n")
                log.flush()
            run.iterations += 1
    except Stopped as stop:
        run.stopped_by = stop.signal
    finally:
        cmd.publish(twist(0.0, 0.0))
        cmd.flush(0.5)
    return run
