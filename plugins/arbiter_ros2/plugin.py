"""Entry point of the arbiter_ros2 plugin: the ``arbiter export`` and ``arbiter drive`` commands."""
from arbiter_core import hookimpl

from . import drive_command, export_command


@hookimpl
def arbiter_add_commands(commands):
    commands.add(export_command)
    commands.add(drive_command)
