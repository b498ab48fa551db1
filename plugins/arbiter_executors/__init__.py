"""Built-in executors: ``local`` (a process pool on this machine) and ``dask``
(an existing dask.distributed cluster)."""
