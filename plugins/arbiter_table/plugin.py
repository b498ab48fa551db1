"""Entry point of the table plugin: registers the ``table`` arbiter (a baseline, not a competitor)."""
from arbiter_core import hookimpl

from .arbiter import TableArbiter


@hookimpl
def arbiter_register(register):
    register.add_arbiter(TableArbiter)
