"""Entry point of the maze simulator plugin."""
from arbiter_core import hookimpl


@hookimpl
def arbiter_register(register):
    pass
