"""Embedding an arbiter in another robot stack's loop, fed from a non-simulated source.

A robot stack (ROS, a vendor SDK, a log player) calls :meth:`ArbiterNode.on_sensors`
once per control period with its latest messages: a laser scan, the rear sonar
ranges, the camera's blobs and the odometer. The node turns them into readings with
the registered Pioneer sensor models, detects the antigens with the registered
detector, lets the idiotypic arbiter choose an antibody, scores the previous choice
with the registered reinforcer (the paper's RL, Eq. 14) and returns the chosen
behaviour's wheel command, which the stack would publish.

Every component is looked up by name through the registry (``arbiter_core.create``);
nothing here imports the robot plugin or the simulator. The sensor models never see a
simulator either: each reads from a tiny adapter that implements the core protocol
it requires (:mod:`arbiter_core.protocols`) over the stack's latest message.

Here the stack is a synthetic recording generated in this script: the robot drives
down a 2 m wide corridor toward an end wall, sees a door marker for a while, then is
stuck (the odometer stops) with a wall close behind it. Run it::

    python examples/embed_callback.py
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

import arbiter_core as ac
from arbiter_core import IterationOutcome
from arbiter_core.protocols import MarkerSighting

ROBOT = "pioneer3dx"
PERIOD = 0.5                                  # s between callbacks: the paper's delta
LASER_BEARINGS = np.radians(np.linspace(-90.0, 90.0, 181))      # right to left, as the stack sends it
SONAR_BEARINGS = np.radians([-90.0, -130.0, -150.0, -170.0, 170.0, 150.0, 130.0, 90.0])


# -- the stack's messages ------------------------------------------------------------

@dataclass(frozen=True)
class Blob:
    """One blob from the stack's blobfinder: bearing (rad, positive left), distance and size (m)."""

    bearing: float
    distance: float
    width: float = 0.3
    height: float = 0.3


@dataclass(frozen=True)
class SensorMessage:
    """What the stack delivers every period."""

    stamp: float
    laser: np.ndarray                     # 181 ranges (m) at LASER_BEARINGS
    sonar: np.ndarray                     # 8 rear ranges (m) at SONAR_BEARINGS
    odometer: float                       # total path length (m)
    blobs: tuple[Blob, ...] = ()
    bumped: bool = False                  # the stack's bumper / stall flag


# -- adapters: the stack's messages behind the core's sensor protocols ---------------

class ScanSource:
    """RangeScanner (and SonarRays, for the sonar ring) over one recorded scan: each requested
    ray reads the recorded range at the nearest recorded bearing (an interpolating adapter
    would do as well)."""

    def __init__(self, bearings: np.ndarray, ranges: np.ndarray):
        self.bearings = np.asarray(bearings, dtype=float)
        self.ranges = np.asarray(ranges, dtype=float)

    def range_scan(self, bearings, max_range, *, offset=(0.0, 0.0)):
        b = np.asarray(bearings, dtype=float)
        diff = np.abs((b[..., None] - self.bearings + math.pi) % (2 * math.pi) - math.pi)
        return np.minimum(self.ranges[diff.argmin(axis=-1)], max_range)

    def range_rays(self, origins, bearings, max_range):
        return self.range_scan(bearings, max_range)


class BlobSource:
    """MarkerCamera over the blobfinder's latest blobs."""

    def __init__(self, blobs):
        self.blobs = tuple(blobs)

    def visible_markers(self, fov, max_range, *, offset=(0.0, 0.0)):
        seen = [MarkerSighting(k, b.bearing, b.distance, 2 * math.atan(b.width / (2 * b.distance)),
                               2 * math.atan(b.height / (2 * b.distance)))
                for k, b in enumerate(self.blobs) if abs(b.bearing) <= fov / 2 and b.distance <= max_range]
        return sorted(seen, key=lambda s: s.distance)


class OdometerSource:
    """Odometer over the stack's odometry total."""

    def __init__(self, total: float):
        self.odometer = float(total)


def sources(msg: SensorMessage) -> dict[str, object]:
    """The protocol adapter each Pioneer sensor reads, by sensor name."""
    return {"laser": ScanSource(LASER_BEARINGS, msg.laser), "sonar": ScanSource(SONAR_BEARINGS, msg.sonar),
            "camera": BlobSource(msg.blobs), "odometry": OdometerSource(msg.odometer)}


# -- the node ----------------------------------------------------------------------

@dataclass
class Decision:
    """One callback's outcome, for logging."""

    stamp: float
    presenting: tuple[int, ...]
    dominant: int
    alpha: int
    chosen: int
    behaviour: str
    command: tuple[float, float]           # (v m/s, omega rad/s) to publish
    tau: float | None                      # score of the previous decision (None on the first)


@dataclass
class ArbiterNode:
    """A callback-style controller: one call per sensor message, one wheel command back."""

    paratope: np.ndarray
    seed: int = 0
    arbiter: str = "idiotypic"
    arbiter_params: dict = field(default_factory=lambda: {"b": 80, "k1": 0.65, "k2": 0.05})

    def __post_init__(self):
        spec = ac.get_registry().get("robot", ROBOT)
        # the stack's data is already real: no simulated noise on the laser; read the
        # sonar at once (its default lazy read is tied to a simulator's clock)
        params = {"laser": {"noise": 0.0}, "sonar": {"lazy": False}}
        self.sensors = {name: ac.create("sensor", name, **params.get(name, {})) for name in spec.sensors}
        self.detector = ac.create("detector", spec.detector)
        self.antibodies = [ac.create("antibody", name) for name in spec.antibodies]
        self.reinforcer = ac.create("reinforcer", spec.reinforcer)
        self.arb = ac.create_arbiter(self.arbiter, **self.arbiter_params)
        self.net = ac.ImmuneNetwork(paratope=self.paratope, idiotope=ac.TABLE3_IDIOTOPE)
        self.rng = np.random.default_rng(self.seed)
        for s in self.sensors.values():
            s.reset(self.rng)
        self.detector.reset()
        self.reinforcer.reset()
        self.arb.reset(self.net, self.rng)
        self.previous = None                # (readings, presentation, selection, message) of the last call

    def read(self, msg: SensorMessage) -> dict[str, object]:
        src = sources(msg)
        return {name: sensor.read(src[name]) for name, sensor in self.sensors.items()}

    def on_sensors(self, msg: SensorMessage) -> Decision:
        """The callback: score the previous choice, then choose the next behaviour."""
        readings = self.read(msg)
        tau = None
        if self.previous is not None:        # the previous action's result, one period later
            before, pres, sel, last = self.previous
            outcome = IterationOutcome(chosen=sel.chosen, collided=msg.bumped, doors_crossed=0,
                                       distance=msg.odometer - last.odometer, duration=msg.stamp - last.stamp)
            tau = float(self.reinforcer.score(before, readings, pres, outcome))
            ac.reinforce(self.net, sel, dominant=pres.dominant, tau=tau)
        pres = self.detector.detect(readings)
        sel = self.arb.select(self.net, pres, rng=self.rng)
        behaviour = self.antibodies[sel.chosen]
        behaviour.start(readings)
        command = tuple(float(c) for c in behaviour.command(readings))
        self.previous = (readings, pres, sel, msg)
        return Decision(msg.stamp, tuple(sorted(pres.presenting)), pres.dominant, sel.alpha, sel.chosen,
                        behaviour.name, command, tau)


# -- a synthetic recording -----------------------------------------------------------

def corridor_scan(ahead: float, half_width: float = 1.0, max_range: float = 8.0) -> np.ndarray:
    """Ranges in a corridor: side walls at +-half_width, an end wall ``ahead`` metres away."""
    c, s = np.cos(LASER_BEARINGS), np.abs(np.sin(LASER_BEARINGS))
    with np.errstate(divide="ignore"):
        end = np.where(c > 1e-9, ahead / c, np.inf)
        side = np.where(s > 1e-9, half_width / s, np.inf)
    return np.minimum(np.minimum(end, side), max_range)


def recording(frames: int = 24, seed: int = 7) -> list[SensorMessage]:
    """A deterministic stream: driving on (0.3 m per period) toward the end wall, which
    comes within 0.55 m at frame 15; a door marker for frames 4-9; stuck (the odometer
    stops, the bumper is pressed) from frame 16 with a wall 0.25 m behind."""
    rng = np.random.default_rng(seed)
    out, odo, ahead = [], 0.0, 4.8
    for k in range(frames):
        stuck = k >= 16
        if not stuck and k:
            odo += 0.3
            ahead = max(0.45, ahead - 0.3)
        laser = np.clip(corridor_scan(ahead) + rng.normal(0.0, 0.01, LASER_BEARINGS.size), 0.0, 8.0)
        behind = 0.25 if stuck else 1.5
        sonar = np.full(SONAR_BEARINGS.size, behind) + rng.normal(0.0, 0.01, SONAR_BEARINGS.size)
        blobs = (Blob(bearing=math.radians(20.0 - 2.0 * k), distance=3.0 - 0.2 * k),) if 4 <= k <= 9 else ()
        out.append(SensorMessage(stamp=k * PERIOD, laser=laser, sonar=sonar, odometer=odo, blobs=blobs,
                                 bumped=stuck))
    return out


def main(frames: int = 24, seed: int = 0, quiet: bool = False) -> list[Decision]:
    paratope = np.random.default_rng(seed).uniform(0.50, 0.75, size=(16, 8))   # as D1-D3
    node = ArbiterNode(paratope=paratope, seed=seed)
    decisions = []
    if not quiet:
        print(f"{'t (s)':>5}  {'antigens':<12} {'dom':>3} {'alpha':>5} {'chosen':>6}  {'behaviour':<15} "
              f"{'v':>5} {'omega':>6}  tau(prev)")
    for msg in recording(frames):
        d = node.on_sensors(msg)
        decisions.append(d)
        if not quiet:
            tau = "" if d.tau is None else f"{d.tau:+.2f}"
            print(f"{d.stamp:5.1f}  {','.join(map(str, d.presenting)):<12} {d.dominant:>3} {d.alpha:>5} "
                  f"{d.chosen:>6}  {d.behaviour:<15} {d.command[0]:5.2f} {d.command[1]:6.2f}  {tau}")
    if not quiet:
        differ = sum(d.chosen != d.alpha for d in decisions)
        print(f"{len(decisions)} decisions, {differ} idiotypic differences (chosen != alpha)")
    return decisions


if __name__ == "__main__":
    main()
