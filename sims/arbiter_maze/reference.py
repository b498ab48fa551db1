"""A simple reactive controller, used only to check that a world is drivable.

It is not the paper's controller and knows nothing of antigens or antibodies: it steers
towards the nearest visible marker, otherwise wanders towards open space, turns away
from close obstacles and turns on the spot after a collision. It uses the same sensor
geometry as the paper's robot (a 181-beam 180 degree laser with 8 m range, a 60 degree
camera with 8 m range) through the simulation's protocols, and speeds in the range
of Table 2's antibodies (up to 1 m/s, M/2). The tests and ``benchmarks/maze_tour.py``
run it through M1 and M2: a maze that this controller cannot finish within the time
limit is badly designed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

BEARINGS = np.linspace(-math.pi / 2, math.pi / 2, 181)
FOV = math.radians(60.0)


@dataclass
class TourResult:
    completed: bool
    time: float
    doors_crossed: int
    collisions: int
    distance: float
    path: np.ndarray = field(repr=False)  # K x 2, the pose every 0.5 s


def reference_tour(sim, seed: int = 0, *, speed: float = 1.0, record_every: int = 5) -> TourResult:
    """Drive ``sim`` (reset with ``seed``) with the reference controller until done."""
    rng = np.random.default_rng(seed)
    sim.reset(seed=seed)
    bias, bias_until = 0.0, 0.0
    backing, turn = 0, 0.0
    collisions = 0
    path = [sim.pose[:2]]
    k = 0
    escape_until, check_at, check_odo = -1.0, 5.0, 0.0
    dodge = 0.0
    while not sim.done:
        scan = sim.range_scan(BEARINGS, 8.0)
        if sim.time >= check_at:                    # little progress for 5 s: wander a while
            if sim.odometer - check_odo < 0.5:
                escape_until = sim.time + float(rng.uniform(3.0, 8.0))
                bias, bias_until = float(rng.uniform(-1.0, 1.0)), escape_until
            check_at, check_odo = sim.time + 5.0, sim.odometer
        markers = sim.visible_markers(FOV, 8.0) if sim.time >= escape_until else []
        front = scan[60:121]                       # +-30 degrees
        if backing > 0:                             # after a collision: turn on the spot
            v, w = 0.0, turn
            backing -= 1
        elif front.min() < 0.45:                    # too close ahead: turn, keeping the direction
            if dodge == 0.0:
                dodge = 1.2 if scan[91:].mean() >= scan[:90].mean() else -1.2
            v, w = 0.0, dodge
        elif markers:
            b = markers[0].bearing
            w = float(np.clip(2.0 * b, -1.5, 1.5))
            v = speed * (0.5 if abs(b) > 0.3 else 1.0)
            near = scan.min()
            if near < 0.6:                          # squeeze through: slow down, keep clear
                i = int(np.argmin(scan))
                w += -0.8 if BEARINGS[i] > 0 else 0.8
                v *= 0.5
        else:
            if sim.time >= bias_until:
                bias = float(rng.uniform(-0.6, 0.6))
                bias_until = sim.time + float(rng.uniform(2.0, 6.0))
            smooth = np.convolve(scan, np.ones(15) / 15, mode="same")
            target = BEARINGS[int(np.argmax(smooth))] + bias
            w = float(np.clip(1.5 * target, -1.5, 1.5))
            v = speed * (0.6 if abs(target) > 0.5 else 1.0)
        if front.min() >= 0.45:
            dodge = 0.0
        if sim.step(v, w):
            collisions += 1
            i = int(np.argmin(scan))                # turn the nearest obstacle away
            turn = -1.2 if BEARINGS[i] > 0 else 1.2
            backing = int(rng.integers(5, 15))
        k += 1
        if k % record_every == 0:
            path.append(sim.pose[:2])
    path.append(sim.pose[:2])
    return TourResult(bool(sim.completed), float(sim.time), int(sim.doors_crossed), collisions,
                      float(sim.odometer), np.array(path))
