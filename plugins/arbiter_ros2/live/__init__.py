"""Live ROS 2 nodes without rclpy, through the ``cyclonedds`` binding (extra ``ros2-live``).

- :mod:`.dds_types`: the ROS 2 messages as IDL structs under ROS 2's DDS type names.
- :mod:`.graph`: a participant on the ROS 2 graph: domain, QoS profiles, topics.
- :mod:`.inputs`: a robot's input topics and the world a live episode runs on.
- :mod:`.node`: ``arbiter node``, the episode loop on a live robot.
- :mod:`.sim_node`: ``arbiter sim-node``, a simulated world as a ROS 2 robot.
- :mod:`.stopping`: a clean exit on SIGINT and SIGTERM.

Only :func:`require_cyclonedds` is imported by the command line; the rest imports cyclonedds.
"""
from __future__ import annotations

import importlib

from arbiter_core.errors import ArbiterInputError

#: The one-line hint printed when cyclonedds is missing.
INSTALL_HINT = "pip install -e '.[ros2-live]'"


def require_cyclonedds() -> None:
    """Import cyclonedds, or raise a one-line error naming the extra."""
    try:
        importlib.import_module("cyclonedds.domain")
    except ImportError as exc:
        raise ArbiterInputError(f"the live ROS 2 nodes need the cyclonedds package ({exc}); "
                                f"install the extra with: {INSTALL_HINT}") from None
