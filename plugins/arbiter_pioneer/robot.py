"""The ``pioneer3dx`` robot: which sensors, detector, antibodies and reinforcer make it."""
from __future__ import annotations

from arbiter_core import RobotSpec

from .antibodies import ANTIBODIES
from .camera import BlobCamera
from .detector import PioneerDetector
from .fused_build import robot_part
from .laser import LaserSensor
from .odometry import OdometrySensor
from .reinforcer import PioneerReinforcer
from .sonar import SonarSensor

SENSORS = (LaserSensor, SonarSensor, BlobCamera, OdometrySensor)

PIONEER3DX = RobotSpec(
    name="pioneer3dx",
    sensors=tuple(c.name for c in SENSORS),
    detector=PioneerDetector.name,
    antibodies=tuple(c.name for c in ANTIBODIES),
    reinforcer=PioneerReinforcer.name,
    radius=0.25,
    delta=0.5,
    description="Pioneer 3-DX: SICK laser, 8 rear sonars, blob camera, odometry; Tables 1 and 2",
    optional={SonarSensor.name: ("blocked behind",), BlobCamera.name: ("door marker seen",)},
    fused=robot_part,
)


def components():
    """(sensor classes, detector class, antibody classes in Table 2 order, reinforcer class)."""
    return SENSORS, PioneerDetector, ANTIBODIES, PioneerReinforcer
