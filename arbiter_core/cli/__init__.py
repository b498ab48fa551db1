"""The ``arbiter`` command line: one module per command (the way tox keeps ``session/cmd/*``).

``arbiter --help`` and ``arbiter CMD --help`` print the usage, generated from the parser
(:func:`arbiter_core.cli.app.usage` gives all of it); :mod:`arbiter_core.cli.app` builds the
parser from the command modules and holds :func:`main`.
"""


def main(argv: list[str] | None = None) -> int:
    """The console script ``arbiter``: see :func:`arbiter_core.cli.app.main`."""
    from arbiter_core.cli.app import main as run_main
    return run_main(argv)
