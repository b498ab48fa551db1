"""Entry point of the arbiter_pioneer plugin: the simulated Pioneer 3-DX of the paper.

Registers the sensors (``laser``, ``sonar``, ``camera``, ``odometry``), the Table 1
detector (``pioneer-antigens``), the sixteen Table 2 antibodies, the RL scores
(``pioneer-rl``) and the robot ``pioneer3dx`` that puts them together.
"""
from arbiter_core import hookimpl

from .robot import PIONEER3DX, components


@hookimpl
def arbiter_register(register):
    sensors, detector, antibodies, reinforcer = components()
    for cls in sensors:
        register.add_sensor(cls)
    register.add_detector(detector)
    for cls in antibodies:
        register.add_antibody(cls)
    register.add_reinforcer(reinforcer)
    register.add_robot(PIONEER3DX)
