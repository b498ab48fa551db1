"""arbiter_turtlebot3: a TurtleBot3 Burger as a second robot for the paper's arbiters.

Its LDS-01 laser (:mod:`.lds`), wheel odometry and an optional camera; Table 1's antigens,
Table 2's antibodies and the RL scores scaled to its size and speed (:mod:`.components`);
every published number with its source (:mod:`.spec`); the robot ``turtlebot3``
(:mod:`.robot`). It shares the paper's robot model with other robots through the core's
:mod:`arbiter_core.robotkit` and imports no other plugin.
"""
from .components import ANTIBODIES, SIZE, SPEED, Tb3Camera, Tb3Detector, Tb3Odometry, Tb3Reinforcer
from .lds import LdsScan, LdsSensor
from .robot import TURTLEBOT3

__all__ = ["ANTIBODIES", "SIZE", "SPEED", "Tb3Camera", "Tb3Detector", "Tb3Odometry", "Tb3Reinforcer",
           "LdsScan", "LdsSensor", "TURTLEBOT3"]
