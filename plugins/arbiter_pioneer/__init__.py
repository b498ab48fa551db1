"""arbiter_pioneer: the simulated Pioneer 3-DX of Whitbrook, Aickelin and Garibaldi.

Sensor models (laser, rear sonars, blob camera, odometry), the eight antigens of
Table 1, the sixteen antibodies of Table 2, the RL scores and the ``pioneer3dx`` robot.
What it shares with other robots (Tables 1 and 2, the RL rules, the readings) is the
core's :mod:`arbiter_core.robotkit`; this plugin holds the Pioneer's sensors and numbers.
"""
from .antibodies import ANTIBODIES, MAX_SPEED, REVERSE_ANTIBODIES, TABLE2
from .camera import Blob, BlobCamera, BlobView
from .detector import ANTIGENS, PRIORITIES, PioneerDetector
from .laser import LaserScan, LaserSensor
from .odometry import Odometry, OdometrySensor
from .reinforcer import PioneerReinforcer
from .robot import PIONEER3DX
from .sonar import P3DX_REAR_SONAR, SonarScan, SonarSensor

__all__ = [
    "ANTIBODIES", "MAX_SPEED", "REVERSE_ANTIBODIES", "TABLE2", "ANTIGENS", "PRIORITIES",
    "PioneerDetector", "PioneerReinforcer", "PIONEER3DX", "P3DX_REAR_SONAR", "Blob", "BlobCamera",
    "BlobView", "LaserScan", "LaserSensor", "Odometry", "OdometrySensor", "SonarScan", "SonarSensor",
]
