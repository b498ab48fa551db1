"""Entry point of the arbiter_ros2 plugin: the ``arbiter export``, ``arbiter drive``, ``arbiter node``
and ``arbiter sim-node`` commands."""
from arbiter_core import hookimpl

from . import drive_command, export_command
from .live import node_command, sim_node_command


@hookimpl
def arbiter_add_commands(commands):
    commands.add(export_command)
    commands.add(drive_command)
    commands.add(node_command)
    commands.add(sim_node_command)
