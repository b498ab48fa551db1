"""Entry point of the arbiter_probabilistic plugin."""
from arbiter_core import hookimpl


@hookimpl
def arbiter_register(register):
    pass
