"""Entry point of the arbiter_executors plugin: registers ``local`` and ``dask``."""
from arbiter_core import hookimpl

from .dask_executor import DaskExecutor
from .local import LocalExecutor


@hookimpl
def arbiter_register(register):
    register.add_executor(LocalExecutor)
    register.add_executor(DaskExecutor)
