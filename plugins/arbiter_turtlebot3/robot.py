"""The ``turtlebot3`` robot (a TurtleBot3 Burger): which sensors, detector, antibodies and reinforcer make it."""
from __future__ import annotations

from arbiter_core import RobotSpec

from . import spec
from .components import ANTIBODIES, Tb3Camera, Tb3Detector, Tb3Odometry, Tb3Reinforcer
from .fused_build import robot_part
from .lds import LdsSensor

SENSORS = (LdsSensor, Tb3Odometry, Tb3Camera)

TURTLEBOT3 = RobotSpec(
    name="turtlebot3",
    sensors=tuple(c.name for c in SENSORS),
    detector=Tb3Detector.name,
    antibodies=tuple(c.name for c in ANTIBODIES),
    reinforcer=Tb3Reinforcer.name,
    radius=spec.RADIUS,
    delta=0.5,
    description="TurtleBot3 Burger: LDS-01 360-degree laser, odometry, an optional camera; Tables 1 and 2 "
                "scaled to 0.22 m/s and 0.105 m",
    optional={Tb3Camera.name: ("door marker seen",)},
    fused=robot_part,
)


def components():
    """(sensor classes, detector class, antibody classes in Table 2 order, reinforcer class)."""
    return SENSORS, Tb3Detector, ANTIBODIES, Tb3Reinforcer
