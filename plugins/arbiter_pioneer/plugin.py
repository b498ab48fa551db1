"""Entry point of the arbiter_pioneer plugin: the simulated Pioneer 3-DX of the paper.

Registers the sensors (``laser``, ``sonar``, ``camera``, ``odometry``), the Table 1
detector (``pioneer-antigens``), the sixteen Table 2 antibodies, the RL scores
(``pioneer-rl``) and the robot ``pioneer3dx`` that puts them together.
"""
from arbiter_core import hookimpl
from arbiter_core.robotkit.registration import register_robot

from .robot import PIONEER3DX, components


@hookimpl
def arbiter_register(register):
    sensors, detector, antibodies, reinforcer = components()
    register_robot(register, PIONEER3DX, sensors=sensors, detector=detector, antibodies=antibodies,
                   reinforcer=reinforcer)
