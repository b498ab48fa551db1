"""Entry point of the arbiter_probabilistic plugin: registers ``probabilistic``,
its presets ``R1`` ... ``R9`` (Table 4) and ``rl-only``."""
from arbiter_core import hookimpl

from .arbiter import ARBITERS


@hookimpl
def arbiter_register(register):
    for cls in ARBITERS:
        register.add_arbiter(cls)
