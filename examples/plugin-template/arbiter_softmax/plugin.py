"""The plugin module named by the ``arbiter`` entry point: registers the arbiter.

Any function marked ``@hookimpl`` and named after a hook of
:mod:`arbiter_core.hookspecs` is called by arbiter; this one adds the components.
"""
from arbiter_core import hookimpl

from .arbiter import SoftmaxArbiter


@hookimpl
def arbiter_register(register):
    register.add_arbiter(SoftmaxArbiter)
