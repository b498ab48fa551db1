"""Entry point of the arbiter_pioneer plugin."""
from arbiter_core import hookimpl


@hookimpl
def arbiter_register(register):
    pass
