"""The Burger's camera, odometry, Table 1 detector, Table 2 antibodies and RL scores: the
core's :mod:`arbiter_core.robotkit` with the Burger's names and numbers.

Scaling (readings, docs/assumptions.md "A second robot: the TurtleBot3 Burger"): the paper's
numbers were set for a robot of radius 0.25 m with M = 2.0 m/s. Table 2 gives two kinds of
linear speed, fixed ones in m/s (slow 0.06, reverse -0.15) and multiples of M (M/2, M). The
fixed ones are moves measured against the robot and its surroundings, so they scale with its
size, ``SIZE = 0.105 / 0.25 = 0.42`` (slow 0.0252 m/s, reverse -0.063 m/s), as do the
distances it perceives (objects, Z_av, blocked behind) and the stall threshold (a third of a
slow move per iteration, as the Pioneer's 0.01 m of 0.03 m). M is the Burger's own top speed,
0.22 m/s (M/2 = 0.11 m/s), and the open-space success, "moved at least 0.75 m", which only an
antibody at M reaches in an iteration, scales with it, ``SPEED = 0.22 / 2.0 = 0.11``. Angular
speeds stay as printed: Table 2's fastest turn, 90 deg/s, is within the Burger's 2.84 rad/s.
"""
from __future__ import annotations

from arbiter_core.robotkit.antibodies import PAPER_MAX_SPEED, table2_antibodies
from arbiter_core.robotkit.antigens import Table1Detector
from arbiter_core.robotkit.camera import BlobCamera
from arbiter_core.robotkit.odometry import OdometrySensor
from arbiter_core.robotkit.reinforcer import Table1Reinforcer

from . import spec
from .lds import LdsSensor

#: The radius the paper's thresholds are read for (m): the project's Pioneer disc.
PAPER_RADIUS = 0.25
#: How the Burger scales the paper's perceived distances (its size) and travelled ones (its top speed).
SIZE = spec.RADIUS / PAPER_RADIUS
SPEED = spec.MAX_LINEAR / PAPER_MAX_SPEED


class Tb3Camera(BlobCamera):
    """A Raspberry Pi Camera Module v2 on the Burger (optional): 62.2 degrees, a 320 x 240 px
    image, markers up to the LDS-01's 3.5 m, placed centrally (as the paper's camera).
    Parameters as :class:`~arbiter_core.robotkit.camera.BlobCamera`'s."""

    name = "tb3-camera"
    DEFAULTS = {"fov": spec.CAMERA_FOV, "max_range": spec.LDS_RANGE_MAX, "width": spec.CAMERA_WIDTH,
                "height": spec.CAMERA_HEIGHT, "offset": (0.0, 0.0)}


class Tb3Odometry(OdometrySensor):
    """The Burger's wheel odometry: the world's total path length (m)."""

    name = "tb3-odometry"


class Tb3Detector(Table1Detector):
    """Table 1's antigens from the LDS-01 (the half ahead for objects and Z_av, the rear arc's
    E_av for blocked behind), the odometry and the optional camera: objects within
    0.55 x 0.42 = 0.231 m, Z_av 0.45 x 0.42 = 0.189 m, blocked behind under 0.35 x 0.42 =
    0.147 m, a stall under 0.01 x 0.42 = 0.0042 m per iteration. No camera, no antigen 7."""

    name = "tb3-antigens"
    DEFAULTS = {"object_distance": 0.55 * SIZE, "zav_threshold": 0.45 * SIZE, "stall_distance": 0.01 * SIZE,
                "blocked_distance": 0.35 * SIZE, "left_first": True, "laser": LdsSensor.name,
                "sonar": LdsSensor.name, "odometry": Tb3Odometry.name, "camera": Tb3Camera.name}


class Tb3Reinforcer(Table1Reinforcer):
    """The RL scores of the paper's robot with the Burger's distances: open-space success
    after 0.75 x 0.11 = 0.0825 m forward, a stall under 0.0042 m, objects within 0.231 m, a
    margin of 0.05 m (five times the LDS-01's 10 mm precision, as the Pioneer's five times
    its laser's noise)."""

    name = "tb3-rl"
    DEFAULTS = {"forward_distance": 0.75 * SPEED, "stall_distance": 0.01 * SIZE, "margin": 0.05,
                "object_distance": 0.55 * SIZE, "laser": LdsSensor.name, "odometry": Tb3Odometry.name,
                "camera": Tb3Camera.name}


#: The sixteen antibodies of Table 2 for the Burger, in Table 2 order (``tb3-reverse-spin-1`` ...).
ANTIBODIES = table2_antibodies(__name__, prefix="tb3-", max_speed=spec.MAX_LINEAR, linear_scale=SIZE,
                               laser=LdsSensor.name, camera=Tb3Camera.name, robot="TurtleBot3 Burger")
(ReverseSpin1, SlowRight15, SlowLeft15, FastCentre, FastLeft15, FastRight15, SlowRight35, SlowLeft35,
 FastLeft35, FastRight35, ReverseSpin2, WanderMax, WanderMin, TrackBlobs, Reverse1, Reverse2) = ANTIBODIES
