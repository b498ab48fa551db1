"""Positioned YAML and typed fields: the schema helpers of every experiment file.

:func:`parse_yaml` parses a file keeping each node's line and column in a
:class:`Source`, so that a field check such as :func:`number_field` fails with
``FILE:LINE:COL: path: message`` (a :class:`ConfigError`). :func:`culprit` finds which
of several changes (``--set`` overrides, sweep axis values) alone causes an error.
"""
from __future__ import annotations

import copy
import re
from collections.abc import Callable, Iterable, Sequence
from typing import Any, NoReturn, TypeVar

import yaml

from arbiter_core.errors import ArbiterInputError, did_you_mean, unknown
from arbiter_core.validation import check_flag, check_integer, check_number, is_number, kind_of

T = TypeVar("T")
NAME_RE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")
#: A flow-mapping entry written without the space after its colon (``{D1:1}``), read as one key.
MISSING_SPACE = re.compile(r"^[^\s:]+:[^\s:]+$")


class ConfigError(ArbiterInputError):
    """A problem in an experiment configuration file, located by file:line:column."""



Path_ = tuple[Any, ...]


class Source:
    """The config text's positions, so errors can say file:line:column."""

    def __init__(self, filename: str):
        self.filename = filename
        self.marks: dict[Path_, tuple[int, int]] = {}
        self.key_marks: dict[Path_, tuple[int, int]] = {}
        #: Hints for keys the YAML likely did not mean, added to an error at or just above them.
        self.hints: dict[Path_, str] = {}

    def where(self, path: Path_, *, key: bool = False) -> str:
        marks = self.key_marks if key and path in self.key_marks else self.marks
        p = tuple(path)
        while p and p not in marks:
            p = p[:-1]
        pos = marks.get(p, self.marks.get((), None))
        if pos is None:
            return f"{self.filename}: "
        return f"{self.filename}:{pos[0] + 1}:{pos[1] + 1}: "

    def fail(self, path: Path_, message: str, *, key: bool = False) -> NoReturn:
        label = format_path(path)
        raise ConfigError(f"{self.where(path, key=key)}{label + ': ' if label else ''}{message}{self.hint(path)}")

    def hint(self, path: Path_) -> str:
        """``"; hint: ..."`` for a key at ``path`` or directly under it that YAML likely misread."""
        p = tuple(path)
        found = [h for hp, h in self.hints.items() if hp == p or hp[:-1] == p]
        return f"; hint: {found[0]}" if found else ""


def format_path(path: Iterable[Any]) -> str:
    """``("stages", 0, "runs")`` -> ``stages[0].runs``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


class YamlLoader(yaml.SafeLoader):
    """The safe loader, reading ``1e9``, ``1E+9`` and ``-2.5e-3`` as numbers: YAML 1.1
    (PyYAML) wants a dot in a float, so it would read them as strings."""


YamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$|^[-+]?\.[0-9_]+[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def is_empty(node: yaml.Node) -> bool:
    """Whether ``node`` is an implicit null: a key given no value at all."""
    return isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:null" and node.value == ""


#: The refusal of a YAML value that contains itself.
INSIDE_ITSELF = "a value inside itself (a YAML alias within its own anchor, such as &a [*a]): expected one that ends"


def parse_yaml(text: str, filename: str = "<config>") -> tuple[Any, Source]:
    """Parse YAML, recording each node's position; a syntax error or a duplicate key
    is a :class:`ConfigError` with file:line:column. Numbers in exponent form without
    a dot (``1e9``) are numbers, not strings."""
    src = Source(filename)
    try:
        node = yaml.compose(text, Loader=YamlLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid YAML"
        where = f"{filename}:{mark.line + 1}:{mark.column + 1}: " if mark else f"{filename}: "
        raise ConfigError(f"{where}YAML syntax error: {problem}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{filename}: YAML error: {' '.join(str(exc).split())}") from None
    if node is None:
        return None, src
    constructor = yaml.SafeLoader("")

    def build(n: yaml.Node, path: Path_, inside: frozenset = frozenset()) -> Any:
        src.marks[path] = (n.start_mark.line, n.start_mark.column)
        if id(n) in inside:
            src.fail(path, INSIDE_ITSELF)
        inside = inside | {id(n)}
        if isinstance(n, yaml.MappingNode):
            out: dict[Any, Any] = {}
            constructor.flatten_mapping(n)
            for knode, vnode in n.value:
                key = constructor.construct_object(knode, deep=True)
                if isinstance(key, (list, dict)):
                    src.marks[path + ("?",)] = (knode.start_mark.line, knode.start_mark.column)
                    src.fail(path + ("?",), "expected a plain key")
                if key in out:
                    src.key_marks[path + (key,)] = (knode.start_mark.line, knode.start_mark.column)
                    src.fail(path + (key,), f"duplicate key {key!r}", key=True)
                src.key_marks[path + (key,)] = (knode.start_mark.line, knode.start_mark.column)
                if isinstance(key, str) and MISSING_SPACE.match(key) and is_empty(vnode):
                    name, _, value = key.partition(":")
                    src.hints[path + (key,)] = (f"YAML reads {key!r} as one key with no value; put a space after "
                                                f"the colon: {{{name}: {value}}}")
                out[key] = build(vnode, path + (key,), inside)
            return out
        if isinstance(n, yaml.SequenceNode):
            return [build(v, path + (i,), inside) for i, v in enumerate(n.value)]
        return constructor.construct_object(n, deep=True)

    try:
        return build(node, ()), src
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark
        where = f"{filename}:{mark.line + 1}:{mark.column + 1}: " if mark else f"{filename}: "
        raise ConfigError(f"{where}YAML error: {exc.problem}") from None


# -- schema helpers -------------------------------------------------------------------

def mapping_field(src: Source, value: Any, path: Path_, allowed: Iterable[str],
             required: Iterable[str] = ()) -> dict[str, Any]:
    if not isinstance(value, dict):
        src.fail(path, f"expected a mapping, got {kind_of(value)}")
    allowed = list(allowed)
    for key in value:
        if not isinstance(key, str):
            src.fail(path + (key,), f"expected a string key, got {kind_of(key)} {key!r}", key=True)
        if key not in allowed:
            src.fail(path + (key,), f"unknown key {key!r}{did_you_mean(key, allowed) or ';'} "
                     f"expected one of: {', '.join(allowed)}", key=True)
    for key in required:
        if key not in value:
            src.fail(path, f"missing required key {key!r}")
    return value


def checked(src: Source, path: Path_, check: Callable[..., T], value: Any, *args: Any, **kwargs: Any) -> T:
    """``check(name, value, ...)`` from :mod:`arbiter_core.validation`, named by ``path``, its
    error turned into a positioned :class:`ConfigError` (``FILE:LINE:COL: path: ...``)."""
    try:
        return check(format_path(path), value, *args, **kwargs)
    except ArbiterInputError as exc:
        raise ConfigError(f"{src.where(path)}{exc}") from None


def integer_field(src: Source, value: Any, path: Path_, *, minimum: int | None = None) -> int:
    return checked(src, path, check_integer, value, low=minimum)


def number_field(src: Source, value: Any, path: Path_, *, positive: bool = False,
                 minimum: float | None = None, maximum: float | None = None) -> float:
    """A finite number; ``positive``: > 0, else >= ``minimum``; <= ``maximum``."""
    if positive and minimum is not None:
        raise ValueError("number_field: give positive or minimum, not both")
    return checked(src, path, check_number, value, low=0.0 if positive else minimum, high=maximum,
                   strict_low=positive)


def string_field(src: Source, value: Any, path: Path_) -> str:
    if not isinstance(value, str) or not value:
        src.fail(path, f"expected a non-empty string, got {kind_of(value)} {value!r}")
    return value


def name_field(src: Source, value: Any, path: Path_) -> str:
    if is_number(value):
        value = str(value)
    string_field(src, value, path)
    if not NAME_RE.match(value):
        src.fail(path, f"expected a name of letters, digits and _ . + - (not starting with . + -), got {value!r}")
    return value


def flag_field(src: Source, value: Any, path: Path_) -> bool:
    return checked(src, path, check_flag, value)


def params_field(src: Source, value: Any, path: Path_) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        src.fail(path, f"expected a mapping of parameters, got {kind_of(value)}")
    for key in value:
        if not isinstance(key, str) or not key.isidentifier():
            src.fail(path + (key,), f"expected a parameter name, got {key!r}", key=True)
    return copy.deepcopy(value)


def fail_unknown(src: Source, path: Path_, what: str, name: str, available: Iterable[str], note: str = "") -> NoReturn:
    src.fail(path, unknown(what, name, available) + note)


def strip_where(message: str, filename: str) -> str:
    """``message`` without its leading ``filename:line:column:`` (for errors whose
    value came from elsewhere than the file's text)."""
    m = re.match(re.escape(filename) + r"(:\d+:\d+)?: ", message)
    return message[m.end():] if m else message




def culprit(message: str, filename: str, candidates: Sequence[T], attempt: Callable[[T], Any]) -> T | None:
    """The first of ``candidates`` whose ``attempt`` alone fails with the same ``message``
    (compared without its ``filename:line:column:``), or None: which ``--set`` override or
    which sweep axis value causes an error."""
    wanted = strip_where(message, filename)
    for candidate in candidates:
        try:
            attempt(candidate)
        except ArbiterInputError as exc:
            if strip_where(str(exc), filename) == wanted:
                return candidate
    return None
