"""Entry point of the arbiter_executors plugin."""
from arbiter_core import hookimpl


@hookimpl
def arbiter_register(register):
    pass
