"""Entry point of the idiotypic plugin: registers the ``idiotypic`` arbiter."""
from arbiter_core import hookimpl

from .arbiter import IdiotypicArbiter


@hookimpl
def arbiter_register(register):
    register.add_arbiter(IdiotypicArbiter)
