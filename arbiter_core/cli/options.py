"""What the commands share: the parser class, number arguments checked by the one
validator, the options several commands take (``--set``, ``-o/--out``, ``--no-plots``), and
:func:`notes_unless_refused` around what a command checks before it acts."""
from __future__ import annotations

import argparse
import contextlib
import warnings
from collections.abc import Callable, Iterator
from typing import Any

from arbiter_core.errors import ArbiterInputError
from arbiter_core.validation import check_count, check_number

PROG = "arbiter"


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``arbiter CMD: error: ...``, exit 2."""

    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def number_type(what: str, *, integer: bool = False, low: float = 0.0, strict_low: bool = False) -> Callable[[str], Any]:
    """An argparse ``type``: the text as a number (an integer with ``integer``) checked by
    :mod:`arbiter_core.validation`; otherwise a one-line error saying ``what`` was expected."""
    def parse(text: str) -> Any:
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        try:
            return check_count("value", value, int(low)) if integer else \
                check_number("value", value, low=low, strict_low=strict_low)
        except ArbiterInputError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text}") from None
    return parse


seconds = number_type("a number of seconds >= 0")
positive_seconds = number_type("a number of seconds > 0", strict_low=True)
positive_int = number_type("a positive integer", integer=True, low=1)
non_negative_int = number_type("an integer >= 0", integer=True, low=0)
positive_float = number_type("a positive number", strict_low=True)


def add_set(parser: argparse.ArgumentParser) -> None:
    """``--set PATH=VALUE`` (repeatable): override one value of the file before validation."""
    parser.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", dest="overrides",
                        help="override one value of the file before validation (repeatable); PATH as a sweep "
                             "axis's (e.g. stages.0.runs), VALUE as YAML (e.g. --set 'stages.0.runs={D1: 1}')")


def add_out(parser: argparse.ArgumentParser, what: str, default_text: str) -> None:
    """``-o/--out PATH`` (also spelt ``--output``): where the command writes ``what``."""
    parser.add_argument("-o", "--out", "--output", dest="out", default=None, metavar="PATH",
                        help=f"{what} (default: {default_text})")


def add_no_plots(parser: argparse.ArgumentParser) -> None:
    """``--no-plots``: write tables and text only."""
    parser.add_argument("--no-plots", action="store_true", help="write no plots (tables and text only)")


@contextlib.contextmanager
def notes_unless_refused() -> Iterator[None]:
    """Hold the warnings raised inside (e.g. a Stage import's note on extra robots) and show
    them once the block has finished: when it raises (a refusal), they are dropped, so that
    the refusal is the one line on stderr."""
    with warnings.catch_warnings(record=True) as held:
        yield
    for w in held:
        warnings.showwarning(w.message, w.category, w.filename, w.lineno)
