"""The TurtleBot3 Burger's published numbers, each with where it is published.

ROBOTIS e-Manual, TurtleBot3 "Specifications" (docs/en/platform/turtlebot3/specifications.md
of ROBOTIS-GIT/emanual): maximum translational velocity 0.22 m/s, maximum rotational velocity
2.84 rad/s (162.72 deg/s), size 138 mm x 178 mm x 192 mm (L x W x H).

ROBOTIS e-Manual, "LDS-01" (more_info/appendix_lds_01.md): distance range 120 ~ 3,500 mm,
angular range 360 degrees, angular resolution 1 degree, scan rate 300 +- 10 rpm (5 Hz),
distance precision +-10 mm (120 ~ 499 mm) and +-3.5 % (500 ~ 3,500 mm).

ROBOTIS-GIT/hls_lfcd_lds_driver, src/hlds_laser_publisher.cpp (the LDS-01's ROS driver):
``angle_min = 0``, ``angle_increment = 2 pi / 360`` (counter-clockwise; ``-pi / 180`` in
its chronological order), 360 ranges, ``range_min = 0.12``, ``range_max = 3.5``; a beam
without a return is published as 0 (``range / 1000.0`` of a zero count).

ROBOTIS-GIT/turtlebot3, turtlebot3_description/urdf/turtlebot3_burger.urdf: ``scan_joint``
from ``base_link`` to ``base_scan`` at xyz (-0.032, 0, 0.172); the wheels at y = +-0.08
(0.160 m apart), radius 0.033 m.

ROBOTIS-GIT/turtlebot3, turtlebot3_navigation2/param/burger.yaml: ``robot_radius: 0.105``
(the costmaps' footprint of the Burger).

ROBOTIS e-Manual, "Raspberry Pi Camera Module v2" (more_info/appendix_raspi_cam.md), the
camera of the TurtleBot3 Waffle Pi and the one a Burger is given here when it has one:
horizontal field of view 62.2 degrees, vertical 48.8 degrees; the e-Manual runs it at
320 x 240.
"""
from __future__ import annotations

import math

#: Maximum translational velocity (m/s).
MAX_LINEAR = 0.22
#: Maximum rotational velocity (rad/s).
MAX_ANGULAR = 2.84
#: The costmap footprint's radius (m).
RADIUS = 0.105

#: LDS-01: beams, their spacing (deg), range (m), scan rate (Hz).
LDS_BEAMS = 360
LDS_STEP_DEG = 1.0
LDS_RANGE_MIN = 0.12
LDS_RANGE_MAX = 3.5
LDS_RATE_HZ = 5.0
#: LDS-01 distance precision: +-10 mm below 0.5 m, +-3.5 % of the range from there.
LDS_PRECISION_NEAR = 0.010
LDS_PRECISION_FAR = 0.035
LDS_PRECISION_SPLIT = 0.5
#: base_link -> base_scan (x, y) (m).
LDS_MOUNT = (-0.032, 0.0)
#: The LDS-01's frame (the URDF's link).
LDS_FRAME = "base_scan"

#: Raspberry Pi Camera Module v2: horizontal field of view (deg), image (px).
CAMERA_FOV = 62.2
CAMERA_WIDTH, CAMERA_HEIGHT = 320, 240


def lds_bearings() -> tuple[float, ...]:
    """The LDS-01's beam angles (rad): 0, 1, ..., 359 degrees, counter-clockwise from ahead."""
    return tuple(math.radians(k * LDS_STEP_DEG) for k in range(LDS_BEAMS))
