"""IR-SIM backend: any world the registry opens, simulated by IR-SIM (``pip install -e '.[irsim]'``).

A world named ``irsim:<world>`` (``irsim:M1``, ``irsim:worlds/my.yaml``, ``irsim:lab.world``)
is the geometry of ``<world>`` (through the registry's :class:`~arbiter_core.protocols.WorldMap`)
rebuilt as IR-SIM objects: walls as line strings, obstacles as polygons, the robot as a
differential-drive disc with a ``lidar2d``. :class:`~.sim.IRSimWorld` implements the core's
:class:`~arbiter_core.protocols.Simulation`, so the Pioneer plugin and every arbiter run on it
unchanged. See docs/assumptions.md ("IR-SIM backend") for its settings.
"""
from .scene import SCHEME, LidarSpec

__all__ = ["SCHEME", "LidarSpec"]
