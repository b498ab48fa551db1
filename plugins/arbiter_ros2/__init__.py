"""arbiter_ros2: ROS 2 messages in and out through MCAP, without ROS (extra ``ros2``:
mcap, mcap-ros2-support, rosbags; ``pip install -e '.[ros2]'``). It imports only the core;
its commands reach the ``arbiter`` command line through the ``arbiter_add_commands`` hook.

- :mod:`.messages`: builders of the ROS 2 messages arbiter reads and writes (plain dicts
  in the field layout of the ROS 2 Humble definitions), and the topic conventions.
- :mod:`.bags`: reading a recorded bag (an ``.mcap`` file, or a rosbag2 directory through
  rosbags) and writing an MCAP file atomically.
- :mod:`.drive`: :class:`~.drive.BagWorld`, a world implementing the core's sensor
  protocols from recorded messages, and :class:`~.drive.LiveFeed`, the same world filled
  as messages arrive.
- :mod:`.decisions`: :func:`~.decisions.drive_bag`, the closed loop's detector, arbiter
  and reinforcer run at every iteration of bag time, and the decisions written as MCAP.
- :mod:`.export`: one recorded run of ``arbiter run`` as ROS 2 messages.
- :mod:`.drive_command`, :mod:`.export_command`: ``arbiter drive`` and ``arbiter export``.

The optional libraries are imported only when used; a missing one is an
:class:`~arbiter_core.errors.ArbiterInputError` naming the extra.
"""
from __future__ import annotations

import importlib
from typing import Any

from arbiter_core.errors import ArbiterInputError

#: The one-line hint printed when a library of the extra is missing.
INSTALL_HINT = "pip install -e '.[ros2]'"


def require(module: str) -> Any:
    """Import ``module`` (one of the extra's libraries) or raise a one-line error naming the extra."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ArbiterInputError(f"ROS 2 messages need the Python package behind {module!r}, "
                                f"which is not installed; install the extra with: {INSTALL_HINT}") from None
