"""Errors raised by arbiter.

Every error a user can cause by bad input derives from :class:`ArbiterInputError`
(itself a :class:`ValueError`), so the CLI can print it on one line and exit with
code 2. Anything else is a bug or an environment failure and exits with code 1.
"""
from __future__ import annotations

import difflib
from collections.abc import Iterable


class ArbiterError(Exception):
    """Base class of every error arbiter raises on purpose."""


class ArbiterInputError(ArbiterError, ValueError):
    """Bad input: a value, a file, a key or a name that is not what was expected."""


class UnknownComponentError(ArbiterInputError, KeyError):
    """A component name that no plugin registered."""

    def __init__(self, kind: str, name: str, available: Iterable[str], note: str = ""):
        self.kind, self.name = kind, name
        self.available = sorted(available)
        super().__init__(unknown(kind, name, self.available) + note)

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return self.args[0]


class DuplicateComponentError(ArbiterError):
    """Two plugins registered a component of the same kind under the same name."""


class PluginError(ArbiterError):
    """A plugin failed while being loaded or while one of its hooks ran."""


def one_line(exc: BaseException | str) -> str:
    """An error (or warning) message on one line: its whitespace runs joined by single
    spaces, or the exception's class name when it has no message."""
    return " ".join(str(exc).split()) or type(exc).__name__


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """Return ``"; did you mean 'x'?"`` for the closest choice, or an empty string."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def unknown(what: str, name: str, choices: Iterable[str]) -> str:
    """``unknown arbiter 'x'; did you mean 'y'? available: a, b`` (the choices sorted; ``none``
    when there are none): the one wording of a name nobody registered or defined."""
    available = sorted(choices)
    return f"unknown {what} {name!r}{did_you_mean(name, available) or ';'} available: {', '.join(available) or 'none'}"


class RunError(ArbiterError):
    """A run of an experiment raised; the message names the run (id, stage, system,
    paratope, seed) and the error."""
