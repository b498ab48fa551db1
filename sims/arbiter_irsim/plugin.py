"""Entry point of the IR-SIM backend: the world scheme ``irsim:`` (see :mod:`arbiter_irsim`)."""
from arbiter_core import hookimpl

from .loader import open_irsim_world
from .scene import SCHEME


@hookimpl
def arbiter_register(register):
    register.add_world_format(SCHEME, open_irsim_world,
                              "IR-SIM backend: irsim:<world> runs any world in IR-SIM (extra 'irsim')")
