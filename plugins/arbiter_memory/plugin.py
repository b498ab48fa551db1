"""Entry point of the memory plugin: registers the ``memory`` arbiter."""
from arbiter_core import hookimpl

from .arbiter import MemoryArbiter


@hookimpl
def arbiter_register(register):
    register.add_arbiter(MemoryArbiter)
