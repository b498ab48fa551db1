"""Entry point of the memory plugin: registers the ``memory`` arbiter (whose choice rule
``arbiter analyze`` fits to other systems' alternatives, through the class itself)."""
from arbiter_core import hookimpl

from .arbiter import MemoryArbiter


@hookimpl
def arbiter_register(register):
    register.add_arbiter(MemoryArbiter)
