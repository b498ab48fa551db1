"""Entry point of the arbiter_turtlebot3 plugin: the TurtleBot3 Burger.

Registers the sensors (``lds-01``, ``tb3-odometry``, ``tb3-camera``), the Table 1 detector
(``tb3-antigens``), the sixteen Table 2 antibodies (``tb3-...``), the RL scores (``tb3-rl``)
and the robot ``turtlebot3`` that puts them together.
"""
from arbiter_core import hookimpl
from arbiter_core.robotkit.registration import register_robot

from .robot import TURTLEBOT3, components


@hookimpl
def arbiter_register(register):
    sensors, detector, antibodies, reinforcer = components()
    register_robot(register, TURTLEBOT3, sensors=sensors, detector=detector, antibodies=antibodies,
                   reinforcer=reinforcer)
