"""The YAML experiment configuration: its parsing, validation and components check.

The format is documented in ``docs/experiments.md``. In short::

    seed: 2010                     # base seed; every run's seed derives from it
    time_limit: 900                # seconds; T of a run that does not finish
    systems:                       # label -> arbiter (and its parameters)
      I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
      R8: {arbiter: R8}
    stages:
      - name: m1
        world: M1
        systems: [I_D, R8]
        runs: {D1: 6, D2: 6}       # replicates per initial paratope
      - name: m2
        world: M2
        systems: [I_D, {best: all, in: m1, by: F}]
        runs: {D1: 6, D3: 6}

:func:`load_experiment` parses and validates the whole file (including creating
every arbiter with its parameters and opening every world once) and raises
:class:`~arbiter_core.errors.ArbiterInputError` with ``file:line:column: path:
message`` on the first problem.
"""
from __future__ import annotations

import copy
import hashlib
import importlib
import json
import math
import os
import re
import sys
from collections.abc import Callable, Iterable, Mapping
import dataclasses
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np
import yaml

from .errors import ArbiterInputError, did_you_mean
from .paratopes import (PAPER_HIGH, PAPER_LOW, expand_glob, generate_paratope, generated_names, is_glob,
                        natural_key)
from .registry import Registry, check_params, get_registry, registry_from_plugins
from .stats import CONFIDENCE, N_BOOT

if TYPE_CHECKING:
    from .sweep import Sweep

BUILTIN_PARATOPES = ("D1", "D2", "D3")
METRICS = ("F", "T", "stalls")
_NAME_RE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")


class ConfigError(ArbiterInputError):
    """A problem in an experiment configuration file, located by file:line:column."""


# -- the validated experiment -----------------------------------------------------

@dataclass(frozen=True)
class SystemSpec:
    """A control system: a label, the registered arbiter it uses, and its parameters."""

    label: str
    arbiter: str
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class BestOf:
    """A stage's system chosen from an earlier stage's outcome: the one of ``among``
    with the lowest mean ``by`` (F, T or stalls) in stage ``stage``."""

    among: tuple[str, ...]
    stage: str
    by: str = "F"
    everyone: bool = field(default=False, compare=False)   # ``best: all`` (baselines are then left out)


@dataclass(frozen=True)
class StageSpec:
    """One stage: a world, its systems and the replicates per initial paratope."""

    name: str
    world: str
    systems: tuple[str | BestOf, ...]
    runs: dict[str, int]
    time_limit: float | None
    world_options: dict[str, Any]

    @property
    def runs_per_system(self) -> int:
        return sum(self.runs.values())


@dataclass
class Experiment:
    """A validated experiment configuration (what the ``arbiter_experiment_*`` hooks receive)."""

    name: str
    path: Path | None
    config: dict[str, Any]            # the normalized configuration, defaults filled in
    seed: int
    robot: str
    delta: float | None
    p_max: float
    plugins: tuple[str, ...]
    components: dict[str, dict[str, Any]]
    paratopes: dict[str, np.ndarray]
    idiotope: np.ndarray | None
    systems: dict[str, SystemSpec]
    reference: str
    stages: list[StageSpec]
    executor: dict[str, Any]
    report: dict[str, Any]
    fingerprint: str = ""
    #: The sweep cell this experiment is (axis name -> value); empty outside a sweep.
    cell: dict[str, Any] = field(default_factory=dict)
    antibodies: tuple[str, ...] = ()
    antigens: tuple[str, ...] = ()
    uses_concentrations: dict[str, bool] = field(default_factory=dict)
    #: Labels of the systems whose arbiter is a baseline (``Arbiter.baseline``), set by check_components.
    baselines: frozenset[str] = frozenset()
    #: The config file's directory: ``plugins`` modules not found on sys.path are looked for there.
    base_dir: Path | None = None

    def stage(self, name: str) -> StageSpec:
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(name)

    @property
    def total_runs(self) -> int:
        """Runs planned over all stages (a stage's chosen systems counted once each)."""
        return sum(len(s.systems) * s.runs_per_system for s in self.stages)


# -- YAML with positions ----------------------------------------------------------

Path_ = tuple[Any, ...]


class _Source:
    """The config text's positions, so errors can say file:line:column."""

    def __init__(self, filename: str):
        self.filename = filename
        self.marks: dict[Path_, tuple[int, int]] = {}
        self.key_marks: dict[Path_, tuple[int, int]] = {}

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
        raise ConfigError(f"{self.where(path, key=key)}{label + ': ' if label else ''}{message}")


def format_path(path: Iterable[Any]) -> str:
    """``("stages", 0, "runs")`` -> ``stages[0].runs``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


class _Loader(yaml.SafeLoader):
    """The safe loader, reading ``1e9``, ``1E+9`` and ``-2.5e-3`` as numbers: YAML 1.1
    (PyYAML) wants a dot in a float, so it would read them as strings."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$|^[-+]?\.[0-9_]+[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def parse_yaml(text: str, filename: str = "<config>") -> tuple[Any, _Source]:
    """Parse YAML, recording each node's position; a syntax error or a duplicate key
    is a :class:`ConfigError` with file:line:column. Numbers in exponent form without
    a dot (``1e9``) are numbers, not strings."""
    src = _Source(filename)
    try:
        node = yaml.compose(text, Loader=_Loader)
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

    def build(n: yaml.Node, path: Path_) -> Any:
        src.marks[path] = (n.start_mark.line, n.start_mark.column)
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
                out[key] = build(vnode, path + (key,))
            return out
        if isinstance(n, yaml.SequenceNode):
            return [build(v, path + (i,)) for i, v in enumerate(n.value)]
        return constructor.construct_object(n, deep=True)

    try:
        return build(node, ()), src
    except yaml.constructor.ConstructorError as exc:
        mark = exc.problem_mark
        where = f"{filename}:{mark.line + 1}:{mark.column + 1}: " if mark else f"{filename}: "
        raise ConfigError(f"{where}YAML error: {exc.problem}") from None


# -- schema helpers -------------------------------------------------------------------

def _mapping(src: _Source, value: Any, path: Path_, allowed: Iterable[str],
             required: Iterable[str] = ()) -> dict[str, Any]:
    if not isinstance(value, dict):
        src.fail(path, f"expected a mapping, got {_kind(value)}")
    allowed = list(allowed)
    for key in value:
        if not isinstance(key, str):
            src.fail(path + (key,), f"expected a string key, got {_kind(key)} {key!r}", key=True)
        if key not in allowed:
            src.fail(path + (key,), f"unknown key {key!r}{did_you_mean(key, allowed)} "
                     f"expected one of: {', '.join(allowed)}", key=True)
    for key in required:
        if key not in value:
            src.fail(path, f"missing required key {key!r}")
    return value


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "a list", dict: "a mapping"}.get(type(value), type(value).__name__)


def _int(src: _Source, value: Any, path: Path_, *, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        src.fail(path, f"expected an integer, got {_kind(value)} {value!r}")
    if minimum is not None and value < minimum:
        src.fail(path, f"expected an integer >= {minimum}, got {value}")
    return value


def _number(src: _Source, value: Any, path: Path_, *, positive: bool = False,
            minimum: float | None = None, maximum: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        src.fail(path, f"expected a finite number, got {_kind(value)} {value!r}")
    if positive and value <= 0:
        src.fail(path, f"expected a number > 0, got {value}")
    if minimum is not None and value < minimum:
        src.fail(path, f"expected a number >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        src.fail(path, f"expected a number <= {maximum}, got {value}")
    return float(value)


def _p_max(src: _Source, value: Any, path: Path_) -> float:
    """The upper clamp of Eq. 14: a number in (0, 1], or ``.inf`` for Eq. 14 as printed (no clamp)."""
    if isinstance(value, float) and value == math.inf:
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value <= 1:
        src.fail(path, f"expected a number in (0, 1] or .inf, got {_kind(value)} {value!r}")
    return float(value)


def _string(src: _Source, value: Any, path: Path_) -> str:
    if not isinstance(value, str) or not value:
        src.fail(path, f"expected a non-empty string, got {_kind(value)} {value!r}")
    return value


def _name(src: _Source, value: Any, path: Path_) -> str:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = str(value)
    _string(src, value, path)
    if not _NAME_RE.match(value):
        src.fail(path, f"expected a name of letters, digits and _ . + - (not starting with . + -), got {value!r}")
    return value


def _bool(src: _Source, value: Any, path: Path_) -> bool:
    if not isinstance(value, bool):
        src.fail(path, f"expected true or false, got {_kind(value)} {value!r}")
    return value


def _params(src: _Source, value: Any, path: Path_) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        src.fail(path, f"expected a mapping of parameters, got {_kind(value)}")
    for key in value:
        if not isinstance(key, str) or not key.isidentifier():
            src.fail(path + (key,), f"expected a parameter name, got {key!r}", key=True)
    return copy.deepcopy(value)


def _unknown(src: _Source, path: Path_, what: str, name: str, available: Iterable[str], note: str = "") -> NoReturn:
    available = sorted(available)
    src.fail(path, f"unknown {what} {name!r}{did_you_mean(name, available)}"
             f"{';' if not did_you_mean(name, available) else ''} available: {', '.join(available) or 'none'}{note}")


# -- matrices (paratope files) -----------------------------------------------------------

def builtin_paratope_path(name: str) -> Path:
    """The shipped CSV of paratope set ``name`` (D1, D2 or D3)."""
    try:
        ref = resources.files("arbiter_core").joinpath("data", "paratopes", f"{name}.csv")
        return Path(str(ref))
    except (ModuleNotFoundError, TypeError):  # pragma: no cover - editable installs
        return Path(__file__).parent / "data" / "paratopes" / f"{name}.csv"


def load_builtin_paratope(name: str) -> np.ndarray:
    """One of the shipped initial paratopes D1, D2, D3 (16 x 8, values in [0.50, 0.75])."""
    if name not in BUILTIN_PARATOPES:
        raise ArbiterInputError(f"unknown paratope {name!r}{did_you_mean(name, BUILTIN_PARATOPES) or ';'} "
                                f"available: {', '.join(BUILTIN_PARATOPES)}")
    return read_matrix(builtin_paratope_path(name))


def read_matrix(path: Path) -> np.ndarray:
    """A numeric CSV (comma or whitespace separated, ``#`` comments) as a 2-D float array."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ArbiterInputError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ArbiterInputError(f"{path}: cannot read: {exc}") from None
    rows = []
    for lineno, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        cells = [c for c in re.split(r"[,\s;]+", line) if c]
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise ArbiterInputError(f"{path}:{lineno}: expected numbers separated by commas, got {line!r}") from None
        if rows and len(rows[-1]) != len(rows[0]):
            raise ArbiterInputError(f"{path}:{lineno}: expected {len(rows[0])} values per row "
                                    f"like the first row, got {len(rows[-1])}")
    if not rows:
        raise ArbiterInputError(f"{path}: no values")
    return np.array(rows, dtype=float)


def _matrix_hash(m: np.ndarray | None) -> str | None:
    if m is None:
        return None
    return hashlib.sha256(np.ascontiguousarray(m, dtype="<f8").tobytes() + str(m.shape).encode()).hexdigest()[:16]


# -- parsing the configuration -------------------------------------------------------------

TOP_KEYS = ("name", "description", "seed", "robot", "time_limit", "delta", "p_max", "plugins",
            "components", "paratopes", "idiotope", "systems", "reference", "stages", "executor", "report",
            "sweep")
STAGE_KEYS = ("name", "world", "systems", "runs", "time_limit", "world_options")
SYSTEM_KEYS = ("arbiter", "params", "description")
BEST_KEYS = ("best", "in", "by")
GENERATED_KEYS = ("count", "low", "high", "seed")
EXECUTOR_KEYS = ("kind", "workers", "address", "timeout")
REPORT_KEYS = ("trajectories", "traces", "plots", "confidence", "bootstrap", "sweep_phi", "targets",
               "sweep_plot_axes", "sweep_region")
#: The keys of ``report`` that only a file with a ``sweep`` may have.
SWEEP_REPORT_KEYS = ("sweep_phi", "targets", "sweep_plot_axes", "sweep_region")
#: How a sweep scores F (Eqs. 16-17): phi from each cell's own stage, or pooled over every cell of the stage.
SWEEP_PHI = ("cell", "stage")
#: The metrics of a sweep's rows (sweep.csv), which ``report.targets`` may name.
SWEEP_METRICS = ("completed_pct", "T", "stalls", "F", "mu_pct", "idiotypic_difference_pct",
                 "idiotypic_difference_stall_pct", "idiotypic_difference_free_pct", "concentration_memory_pct")
TARGET_KEYS = ("system", "stage", "values")


def load_experiment(path: str | os.PathLike, *, registry: Registry | None = None,
                    check: bool = True, overrides: Iterable[str] = ()) -> Experiment | Sweep:
    """Read, parse and validate an experiment file; see :func:`parse_experiment`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ArbiterInputError(f"{p}: file not found") from None
    except IsADirectoryError:
        raise ArbiterInputError(f"{p}: expected a YAML file, got a directory") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ArbiterInputError(f"{p}: cannot read: {exc}") from None
    return parse_experiment(text, filename=str(p), base_dir=p.parent, default_name=p.stem,
                            registry=registry, check=check, path=p, overrides=overrides)


def parse_experiment(text: str, *, filename: str = "<config>", base_dir: Path | None = None,
                     default_name: str = "experiment", registry: Registry | None = None,
                     check: bool = True, path: Path | None = None, overrides: Iterable[str] = ()) -> Experiment | Sweep:
    """Validate the whole configuration ``text``: an :class:`Experiment`, or for a file
    with a ``sweep`` key a :class:`~arbiter_core.sweep.Sweep` of them (one per cell).

    ``overrides`` (``PATH=VALUE`` strings, as ``arbiter run --set``) change the parsed
    file before validation; an error they cause names the ``--set``.
    """
    data, src = parse_yaml(text, filename)
    overrides = list(overrides)

    def build(d: Any) -> Any:
        kw = dict(base_dir=base_dir, default_name=default_name, registry=registry, check=check, path=path)
        if isinstance(d, dict) and d.get("sweep") is not None:
            from .sweep import sweep_from_data  # the sweep layer builds on this module
            return sweep_from_data(d, src, **kw)
        _no_sweep_report_keys(src, d)
        return experiment_from_data(d, src, **kw)

    if not overrides:
        return build(data)
    from .addressing import apply_overrides
    try:
        return build(apply_overrides(data, overrides))
    except ConfigError as exc:
        message = str(exc)  # which --set caused it? (the file alone, or one --set alone, may fail the same way)
    culprit = " ".join(f"--set {o}" for o in overrides)
    for candidates in ([], *([o] for o in overrides)):
        try:
            build(apply_overrides(data, candidates))
        except ArbiterInputError as exc:
            if str(exc) == message:
                if not candidates:
                    raise ConfigError(message) from None  # the file's own problem
                culprit = f"--set {candidates[0]}"
                break
    raise ConfigError(f"{culprit}: {strip_where(message, filename)}") from None


def _no_sweep_report_keys(src: _Source, data: Any) -> None:
    """``report.sweep_phi`` and ``report.targets`` score a sweep's cells: in a file
    without ``sweep`` they would do nothing, so they are an error there."""
    rep = data.get("report") if isinstance(data, dict) else None
    for key in SWEEP_REPORT_KEYS:
        if isinstance(rep, dict) and key in rep:
            src.fail(("report", key), "only for a file with a sweep (it scores the sweep's cells); "
                     "remove it or add a sweep", key=True)


def strip_where(message: str, filename: str) -> str:
    """``message`` without its leading ``filename:line:column:`` (for errors whose
    value came from elsewhere than the file's text)."""
    m = re.match(re.escape(filename) + r"(:\d+:\d+)?: ", message)
    return message[m.end():] if m else message


def experiment_from_data(data: Any, src: _Source, *, base_dir: Path | None = None,
                         default_name: str = "experiment", registry: Registry | None = None,
                         check: bool = True, path: Path | None = None) -> Experiment:
    """Validate a parsed configuration (``data``, positions in ``src``) as one experiment.

    With ``check`` (the default) every component is also checked against the
    registry: the robot and its components (with the ``components`` parameters),
    every system's arbiter created with its parameters, every world opened once,
    every paratope's shape against the robot, the executor kind.
    """
    if data is None:
        src.fail((), "empty configuration; expected a mapping with at least 'systems' and 'stages'")
    base_dir = base_dir or Path.cwd()
    top = _mapping(src, data, (), TOP_KEYS, required=("systems", "stages"))

    name = _name(src, top.get("name", default_name), ("name",)) if "name" in top else default_name
    seed = _int(src, top.get("seed", 0), ("seed",), minimum=0)
    robot = _string(src, top.get("robot", "pioneer3dx"), ("robot",))
    time_limit = None
    if top.get("time_limit") is not None:
        time_limit = _number(src, top["time_limit"], ("time_limit",), positive=True)
    delta = None
    if top.get("delta") is not None:
        delta = _number(src, top["delta"], ("delta",), positive=True)
    p_max = _p_max(src, top.get("p_max", 1.0), ("p_max",))

    plugins_raw = top.get("plugins") or []
    if not isinstance(plugins_raw, list):
        src.fail(("plugins",), f"expected a list of importable module names, got {_kind(plugins_raw)}")
    plugins = tuple(_string(src, m, ("plugins", i)) for i, m in enumerate(plugins_raw))

    comps_raw = top.get("components") or {}
    if not isinstance(comps_raw, dict):
        src.fail(("components",), f"expected a mapping of component name -> parameters, got {_kind(comps_raw)}")
    components = {str(k): _params(src, v, ("components", k)) for k, v in comps_raw.items()}

    # paratope sets: the built-ins plus files named in the config plus generated sets
    par_raw = top.get("paratopes") or {}
    if not isinstance(par_raw, dict):
        src.fail(("paratopes",), f"expected a mapping of name -> CSV file or generated set, got {_kind(par_raw)}")
    paratope_sources: dict[str, str] = {n: f"builtin:{n}" for n in BUILTIN_PARATOPES}
    paratopes: dict[str, np.ndarray] = {}
    generated: dict[str, dict[str, Any]] = {}
    for key, value in par_raw.items():
        if isinstance(value, dict):
            members = _generated_set(src, key, value, p_max)
            for pname in members:
                if pname in generated:
                    src.fail(("paratopes", key), f"generated paratope {pname} clashes with generated set "
                             f"{generated[pname]['source'].removeprefix('random:')!r}", key=True)
            generated.update(members)
    for key, value in par_raw.items():
        if isinstance(value, dict):
            continue
        pname = _name(src, key, ("paratopes", key))
        if pname in generated:
            src.fail(("paratopes", key), f"paratope name {pname!r} clashes with generated set "
                     f"{generated[pname]['source'].removeprefix('random:')!r}", key=True)
        if not isinstance(value, str) or not value:
            src.fail(("paratopes", key), f"expected a CSV file or {{random: {{count, seed, low, high}}}}, "
                     f"got {_kind(value)} {value!r}")
        file = value
        fpath = (base_dir / file) if not Path(file).is_absolute() else Path(file)
        try:
            paratopes[pname] = read_matrix(fpath)
        except ArbiterInputError as exc:
            src.fail(("paratopes", key), str(exc))
        paratope_sources[pname] = file
    for pname, gen in generated.items():
        if pname in paratope_sources:  # a built-in name (file names were checked above)
            src.fail(("paratopes", gen["source"].removeprefix("random:")), f"generated paratope {pname} "
                     f"clashes with the built-in paratope {pname}; choose another prefix", key=True)
        paratope_sources[pname] = gen["source"]
    idiotope = None
    if top.get("idiotope") is not None:
        file = _string(src, top["idiotope"], ("idiotope",))
        fpath = (base_dir / file) if not Path(file).is_absolute() else Path(file)
        try:
            idiotope = read_matrix(fpath)
        except ArbiterInputError as exc:
            src.fail(("idiotope",), str(exc))

    # systems
    sys_raw = top["systems"]
    if not isinstance(sys_raw, dict) or not sys_raw:
        src.fail(("systems",), f"expected a non-empty mapping of label -> arbiter, got {_kind(sys_raw)}")
    systems: dict[str, SystemSpec] = {}
    for key, value in sys_raw.items():
        path_ = ("systems", key)
        label = _name(src, key, path_)
        if isinstance(value, str):
            systems[label] = SystemSpec(label, value, {})
            continue
        m = _mapping(src, value, path_, SYSTEM_KEYS, required=("arbiter",))
        systems[label] = SystemSpec(label, _string(src, m["arbiter"], path_ + ("arbiter",)),
                                    _params(src, m.get("params"), path_ + ("params",)))

    if "reference" in top:
        reference = _name(src, top["reference"], ("reference",))
        if reference not in systems:
            _unknown(src, ("reference",), "system", reference, systems)
    else:
        reference = next((s.label for s in systems.values() if s.arbiter == "idiotypic"), next(iter(systems)))

    # stages
    st_raw = top["stages"]
    if not isinstance(st_raw, list) or not st_raw:
        src.fail(("stages",), f"expected a non-empty list of stages, got {_kind(st_raw)}")
    stages: list[StageSpec] = []
    seen_stage: set[str] = set()
    for i, item in enumerate(st_raw):
        path_ = ("stages", i)
        m = _mapping(src, item, path_, STAGE_KEYS, required=("world", "systems", "runs"))
        sname = _name(src, m.get("name", f"stage{i + 1}"), path_ + ("name",))
        if sname in seen_stage:
            src.fail(path_ + ("name",), f"duplicate stage name {sname!r}")
        world = _string(src, m["world"], path_ + ("world",))
        slimit = time_limit
        if m.get("time_limit") is not None:
            slimit = _number(src, m["time_limit"], path_ + ("time_limit",), positive=True)
        wopts = _params(src, m.get("world_options"), path_ + ("world_options",))
        runs_raw = m["runs"]
        if not isinstance(runs_raw, dict) or not runs_raw:
            src.fail(path_ + ("runs",), f"expected a mapping of paratope -> replicates, e.g. "
                     f"{{D1: 6, D2: 6}}, got {_kind(runs_raw)}")
        runs = _stage_runs(src, runs_raw, path_ + ("runs",), paratope_sources)
        sl_raw = m["systems"]
        if not isinstance(sl_raw, list) or not sl_raw:
            src.fail(path_ + ("systems",), f"expected a non-empty list of system labels, got {_kind(sl_raw)}")
        entries: list[str | BestOf] = []
        for j, entry in enumerate(sl_raw):
            epath = path_ + ("systems", j)
            if isinstance(entry, dict):
                entries.append(_best_of(src, entry, epath, stages, systems, reference))
                continue
            label = _name(src, entry, epath)
            if label not in systems:
                _unknown(src, epath, "system", label, systems)
            if label in entries:
                src.fail(epath, f"system {label!r} listed twice in this stage")
            entries.append(label)
        stages.append(StageSpec(sname, world, tuple(entries), runs, slimit, wopts))
        seen_stage.add(sname)

    ex_raw = top.get("executor", {}) or {}
    if isinstance(ex_raw, str):
        ex_raw = {"kind": ex_raw}
    exm = _mapping(src, ex_raw, ("executor",), EXECUTOR_KEYS)
    executor = {"kind": _string(src, exm.get("kind", "local"), ("executor", "kind")),
                "workers": None if exm.get("workers") is None
                else _int(src, exm["workers"], ("executor", "workers"), minimum=1),
                "address": None if exm.get("address") is None
                else _string(src, exm["address"], ("executor", "address"))}
    if exm.get("timeout") is not None:
        executor["timeout"] = _number(src, exm["timeout"], ("executor", "timeout"), positive=True)
    rep = _mapping(src, top.get("report", {}) or {}, ("report",), REPORT_KEYS)
    report = {"trajectories": _int(src, rep.get("trajectories", 3), ("report", "trajectories"), minimum=0),
              "traces": _bool(src, rep.get("traces", True), ("report", "traces")),
              "plots": _bool(src, rep.get("plots", True), ("report", "plots")),
              "confidence": _number(src, rep.get("confidence", CONFIDENCE), ("report", "confidence"), positive=True),
              "bootstrap": _int(src, rep.get("bootstrap", N_BOOT), ("report", "bootstrap"), minimum=1)}
    if report["confidence"] >= 1:
        src.fail(("report", "confidence"), f"expected a number in (0, 1), got {report['confidence']:g}")
    report["sweep_phi"] = rep.get("sweep_phi", "cell")
    if report["sweep_phi"] not in SWEEP_PHI:
        src.fail(("report", "sweep_phi"), f"expected one of: {', '.join(SWEEP_PHI)}, got {report['sweep_phi']!r}")
    if rep.get("targets") is not None:
        report["targets"] = _targets(src, rep["targets"], ("report", "targets"), systems, stages)
    if rep.get("sweep_plot_axes") is not None:
        report["sweep_plot_axes"] = _plot_axes(src, rep["sweep_plot_axes"], ("report", "sweep_plot_axes"))
    if rep.get("sweep_region") is not None:
        report["sweep_region"] = _region(src, rep["sweep_region"], ("report", "sweep_region"))

    # every paratope used, loaded (built-ins lazily; generated ones in check_components)
    for s in stages:
        for pname in s.runs:
            if pname not in paratopes and pname not in generated:
                paratopes[pname] = load_builtin_paratope(pname)
    for pname, mat in paratopes.items():
        if mat.ndim != 2:
            src.fail(("paratopes", pname), "expected a 2-D matrix")
        if not np.all(np.isfinite(mat)) or mat.min() < 0 or mat.max() > p_max:
            src.fail(("paratopes", pname) if pname in par_raw else ("stages",),
                     f"paratope {pname} ({paratope_sources[pname]}): expected values in [0, {p_max:g}], "
                     f"found {mat.min():g} .. {mat.max():g}")

    config = {
        "name": name, "description": top.get("description"), "seed": seed, "robot": robot,
        "time_limit": time_limit, "delta": delta, "p_max": p_max, "plugins": list(plugins),
        "components": components,
        "paratopes": {n: generated[n] if n in generated else
                      {"source": paratope_sources[n], "sha256": _matrix_hash(paratopes[n])}
                      for n in sorted([*paratopes, *generated], key=natural_key)},
        "idiotope": None if idiotope is None else {"source": top["idiotope"], "sha256": _matrix_hash(idiotope)},
        "systems": {s.label: {"arbiter": s.arbiter, "params": s.params} for s in systems.values()},
        "reference": reference,
        "stages": [{"name": s.name, "world": s.world, "world_options": s.world_options,
                    "time_limit": s.time_limit, "runs": s.runs,
                    "systems": [e if isinstance(e, str) else {"best": list(e.among), "in": e.stage, "by": e.by}
                                for e in s.systems]} for s in stages],
        "executor": executor, "report": report,
    }
    exp = Experiment(name=name, path=path, config=config, seed=seed, robot=robot, delta=delta,
                     p_max=p_max, plugins=plugins, components=components, paratopes=paratopes,
                     idiotope=idiotope, systems=systems, reference=reference, stages=stages,
                     executor=executor, report=report, fingerprint=fingerprint(config),
                     base_dir=Path(base_dir).resolve())
    if check:
        check_components(exp, src, registry)
    return exp


def _generated_set(src: _Source, key: Any, value: dict, p_max: float) -> dict[str, dict[str, Any]]:
    """The normalized config entries of a generated paratope set ``key: {random: {...}}``
    (its members' matrices are drawn in :func:`check_components`, with the robot's shape)."""
    path_ = ("paratopes", key)
    prefix = _name(src, key, path_)
    spec = _mapping(src, _mapping(src, value, path_, ("random",), required=("random",))["random"],
                    path_ + ("random",), GENERATED_KEYS, required=("count", "seed"))
    rpath = path_ + ("random",)
    count = _int(src, spec["count"], rpath + ("count",), minimum=1)
    seed = _int(src, spec["seed"], rpath + ("seed",), minimum=0)
    low = _number(src, spec.get("low", PAPER_LOW), rpath + ("low",), minimum=0.0)
    high = _number(src, spec.get("high", PAPER_HIGH), rpath + ("high",), minimum=low)
    if high > p_max:
        src.fail(rpath + ("high",), f"expected a number <= p_max = {p_max:g}, got {high:g}")
    rand = {"count": count, "low": low, "high": high, "seed": seed}
    return {n: {"source": f"random:{prefix}", "random": rand, "index": i, "sha256": None}
            for i, n in enumerate(generated_names(prefix, count))}


def _stage_runs(src: _Source, runs_raw: dict, path: Path_, paratope_sources: Mapping[str, str]) -> dict[str, int]:
    """A stage's ``runs``: paratope name or fnmatch glob -> replicates; a glob expands
    to the matching paratopes in natural order (G0, G1, ..., G10)."""
    runs: dict[str, int] = {}
    named_by: dict[str, str] = {}
    for pkey, count in runs_raw.items():
        kpath = path + (pkey,)
        if isinstance(pkey, str) and is_glob(pkey):
            names = expand_glob(pkey, paratope_sources)
            if not names:
                src.fail(kpath, f"no paratope matches {pkey!r}; available: "
                         f"{', '.join(sorted(paratope_sources, key=natural_key))}", key=True)
        else:
            pname = _name(src, pkey, kpath)
            if pname not in paratope_sources:
                members = [n for n, source in paratope_sources.items() if source == f"random:{pname}"]
                if members:
                    src.fail(kpath, f"{pname!r} is a generated set; name its paratopes "
                             f"({members[0]} .. {members[-1]}) or a glob such as {pname + '*'!r}", key=True)
                _unknown(src, kpath, "paratope", pname, paratope_sources)
            names = [pname]
        replicates = _int(src, count, kpath, minimum=1)
        for pname in names:
            if pname in runs:
                src.fail(kpath, f"paratope {pname} is already named by {named_by[pname]!r} in these runs", key=True)
            runs[pname], named_by[pname] = replicates, str(pkey)
    return runs


def _plot_axes(src: _Source, raw: Any, path: Path_) -> list[str]:
    """``report.sweep_plot_axes``: one or two axis names, drawn first (checked against
    the axes by :func:`arbiter_core.sweep.sweep_from_data`)."""
    if not isinstance(raw, list) or not 1 <= len(raw) <= 2:
        src.fail(path, f"expected a list of one or two sweep axis names, got {_kind(raw)} {raw!r}")
    names = [_name(src, v, path + (i,)) for i, v in enumerate(raw)]
    if len(set(names)) != len(names):
        src.fail(path, f"expected two different axes, got {names[0]!r} twice")
    return names


def _region(src: _Source, raw: Any, path: Path_) -> dict[str, list[float]]:
    """``report.sweep_region``: axis name -> [low, high], a closed box of the sweep
    (its names are checked against the axes by :func:`arbiter_core.sweep.sweep_from_data`)."""
    if not isinstance(raw, dict) or not raw:
        src.fail(path, f"expected a mapping of axis name -> [low, high], got {_kind(raw)}")
    out: dict[str, list[float]] = {}
    for name, bounds in raw.items():
        where = path + (name,)
        _name(src, name, where)
        if not isinstance(bounds, list) or len(bounds) != 2:
            src.fail(where, f"expected [low, high], got {_kind(bounds)} {bounds!r}")
        lo, hi = (_number(src, b, where + (i,)) for i, b in enumerate(bounds))
        if lo > hi:
            src.fail(where, f"expected low <= high, got [{lo:g}, {hi:g}]")
        out[str(name)] = [lo, hi]
    return out


def _targets(src: _Source, raw: Any, path: Path_, systems: Mapping[str, SystemSpec],
             stages: Iterable[StageSpec]) -> dict[str, Any]:
    """``report.targets``: the system (and stage) whose sweep rows are scored against
    target values of :data:`SWEEP_METRICS` (see :mod:`arbiter_core.sweep_rank`)."""
    m = _mapping(src, raw, path, TARGET_KEYS, required=("system", "values"))
    system = _name(src, m["system"], path + ("system",))
    if system not in systems:
        _unknown(src, path + ("system",), "system", system, systems)
    stage = None
    if m.get("stage") is not None:
        stage = _name(src, m["stage"], path + ("stage",))
        names = [s.name for s in stages]
        if stage not in names:
            _unknown(src, path + ("stage",), "stage", stage, names)
    vals = m["values"]
    if not isinstance(vals, dict) or not vals:
        src.fail(path + ("values",), f"expected a non-empty mapping of metric -> target value, got {_kind(vals)}")
    values: dict[str, float] = {}
    for metric, target in vals.items():
        if metric not in SWEEP_METRICS:
            src.fail(path + ("values", metric), f"unknown metric {metric!r}{did_you_mean(str(metric), SWEEP_METRICS)} "
                     f"expected one of: {', '.join(SWEEP_METRICS)}", key=True)
        values[metric] = _number(src, target, path + ("values", metric))
        if values[metric] == 0:
            src.fail(path + ("values", metric), "expected a target other than 0 (distances are relative to it)")
    return {"system": system, "stage": stage, "values": values}


def _best_of(src: _Source, entry: dict, path: Path_, stages: list[StageSpec],
             systems: dict[str, SystemSpec], reference: str) -> BestOf:
    m = _mapping(src, entry, path, BEST_KEYS, required=("best",))
    if not stages:
        src.fail(path, "'best' needs an earlier stage to choose from; this is the first stage")
    if "in" in m:
        sname = _name(src, m["in"], path + ("in",))
        ref = next((s for s in stages if s.name == sname), None)
        if ref is None:
            _unknown(src, path + ("in",), "earlier stage", sname, [s.name for s in stages])
    else:
        ref = stages[-1]
    static = [e for e in ref.systems if isinstance(e, str)]
    among_raw = m["best"]
    if among_raw == "all":
        among = [e for e in static if e != reference]
    elif isinstance(among_raw, list) and among_raw:
        among = []
        for k, label in enumerate(among_raw):
            label = _name(src, label, path + ("best", k))
            if label not in systems:
                _unknown(src, path + ("best", k), "system", label, systems)
            if label not in static:
                src.fail(path + ("best", k), f"system {label!r} is not run in stage {ref.name!r} "
                         f"(its systems: {', '.join(static)})")
            among.append(label)
    else:
        src.fail(path + ("best",), f"expected 'all' or a non-empty list of system labels, got {_kind(among_raw)}")
    if not among:
        src.fail(path + ("best",), f"no system to choose from in stage {ref.name!r}")
    by = m.get("by", "F")
    if by not in METRICS:
        src.fail(path + ("by",), f"unknown metric {by!r}{did_you_mean(str(by), METRICS)} "
                 f"expected one of: {', '.join(METRICS)}")
    return BestOf(tuple(dict.fromkeys(among)), ref.name, by, among_raw == "all")


def fingerprint(config: Mapping[str, Any]) -> str:
    """A hash of everything in a normalized config that changes what a run produces
    (not the name, description, executor or report options, nor file names of
    paratopes: only their values)."""
    c = {k: v for k, v in config.items() if k not in ("name", "description", "executor", "report")}
    c["paratopes"] = {n: p["sha256"] if p["sha256"] is not None else p  # generated, not yet drawn
                      for n, p in config["paratopes"].items()}
    if config.get("idiotope"):
        c["idiotope"] = config["idiotope"]["sha256"]
    return hashlib.sha256(json.dumps(c, sort_keys=True, default=str).encode()).hexdigest()[:20]


# -- checks against the registry ------------------------------------------------------------

def _draw_generated(exp: Experiment, shape: tuple[int, int]) -> None:
    """Draw the generated paratopes with the robot's N x L, record their SHA-256 in
    the normalized config and refresh the fingerprint."""
    entries = {n: e for n, e in exp.config["paratopes"].items() if "random" in e}
    for pname, entry in entries.items():
        r = entry["random"]
        mat = generate_paratope(r["seed"], entry["index"], r["low"], r["high"], shape)
        exp.paratopes[pname] = mat
        entry["sha256"] = _matrix_hash(mat)
    if entries:
        exp.fingerprint = fingerprint(exp.config)


_PLUGIN_REGISTRIES: dict[tuple[tuple[str, ...], str | None], Registry] = {}


def experiment_registry(plugins: Iterable[str] = (), base_dir: str | os.PathLike | None = None) -> Registry:
    """The registry an experiment's runs use: the entry points plus its ``plugins``
    modules. Built once per process and per set of plugin modules.

    A module not importable from ``sys.path`` is looked for in ``base_dir`` (the
    config file's directory), which is then appended to ``sys.path``.
    """
    names = tuple(plugins)
    if not names:
        return get_registry()
    key = (names, None if base_dir is None else str(base_dir))
    reg = _PLUGIN_REGISTRIES.get(key)
    if reg is None:
        mods = [_import_plugin(i, name, base_dir) for i, name in enumerate(names)]
        reg = _PLUGIN_REGISTRIES[key] = registry_from_plugins(mods, entry_points=True)
    return reg


def _import_plugin(i: int, name: str, base_dir: str | os.PathLike | None) -> Any:
    top = name.split(".")[0]
    beside = Path(base_dir) if base_dir is not None else None
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        found = beside is not None and ((beside / f"{top}.py").is_file() or (beside / top / "__init__.py").is_file())
        if exc.name != top or not found:
            where = f" (nor in {beside})" if exc.name == top and beside is not None else ""
            raise ArbiterInputError(f"plugins[{i}]: cannot import {name!r}{where}: {exc}") from None
    except ImportError as exc:
        raise ArbiterInputError(f"plugins[{i}]: cannot import {name!r}: {exc}") from None
    if str(beside) not in sys.path:
        sys.path.append(str(beside))
    importlib.invalidate_caches()
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        raise ArbiterInputError(f"plugins[{i}]: cannot import {name!r}: {exc}") from None


def check_components(exp: Experiment, src: _Source | None = None,
                     registry: Registry | None = None) -> Registry:
    """Check every name and parameter in ``exp`` against the registry: create the
    robot's components, every arbiter, open every world once, check paratope shapes."""
    src = src or _Source(str(exp.path or "<config>"))
    if registry is None:
        try:
            registry = experiment_registry(exp.plugins, exp.base_dir)
        except ArbiterInputError as exc:
            src.fail(("plugins",), str(exc))

    def attempt(path: Path_, fn: Callable[[], Any]) -> Any:
        try:
            return fn()
        except ArbiterInputError as exc:
            src.fail(path, str(exc))
        except (TypeError, ValueError) as exc:  # a component rejecting its parameters
            src.fail(path, f"{type(exc).__name__}: {exc}")

    if exp.robot not in registry.names("robot"):
        _unknown(src, ("robot",), "robot", exp.robot, registry.names("robot"), registry.failure_note())
    spec = registry.get("robot", exp.robot)
    kinds = {"sensor": spec.sensors, "detector": (spec.detector,), "antibody": spec.antibodies,
             "reinforcer": (spec.reinforcer,)}
    made: dict[str, Any] = {}
    for kind, names in kinds.items():
        for cname in names:
            made[cname] = attempt(("components", cname) if cname in exp.components else ("robot",),
                                  lambda k=kind, n=cname: registry.create(k, n, **exp.components.get(n, {})))
    for cname in exp.components:
        if cname not in made:
            _unknown(src, ("components", cname), f"component of robot {exp.robot!r}", cname, made)
    detector = made[spec.detector]
    N, L = len(spec.antibodies), len(detector.antigens)
    exp.antibodies, exp.antigens = tuple(spec.antibodies), tuple(detector.antigens)
    _draw_generated(exp, (N, L))
    for pname, mat in exp.paratopes.items():
        if mat.shape != (N, L):
            where = ("paratopes", pname) if not exp.config["paratopes"][pname]["source"].startswith("builtin:") \
                else ("stages",)
            src.fail(where, f"paratope {pname} ({exp.config['paratopes'][pname]['source']}): expected a "
                     f"{N} x {L} matrix for robot {exp.robot!r}, got {mat.shape[0]} x {mat.shape[1]}")
    if exp.idiotope is not None and exp.idiotope.shape != (N, L):
        src.fail(("idiotope",), f"expected a {N} x {L} matrix for robot {exp.robot!r}, "
                 f"got {exp.idiotope.shape[0]} x {exp.idiotope.shape[1]}")
    for label, s in exp.systems.items():
        path_ = ("systems", label, "arbiter")
        if s.arbiter not in registry.names("arbiter"):
            _unknown(src, path_, "arbiter", s.arbiter, registry.names("arbiter"), registry.failure_note())
        attempt(("systems", label, "params") if s.params else path_,
                lambda s=s: registry.create("arbiter", s.arbiter, **s.params))
        exp.uses_concentrations[label] = bool(getattr(registry.get("arbiter", s.arbiter),
                                                      "uses_concentrations", False))
    _drop_baselines(exp, src, registry)
    opened: set[tuple[str, str]] = set()
    for i, st in enumerate(exp.stages):
        key = (st.world, json.dumps(st.world_options, sort_keys=True, default=str))
        if key in opened:
            continue
        opts = dict(st.world_options)
        opts.setdefault("robot_radius", spec.radius)
        if st.time_limit is not None:
            opts["time_limit"] = st.time_limit
        sim = attempt(("stages", i, "world"), lambda w=st.world, o=opts: registry.open_world(w, **o))
        opened.add(key)
        _check_delta(src, exp.delta if exp.delta is not None else spec.delta, sim, exp.delta is not None, i, st)
    kind = exp.executor["kind"]
    if kind not in registry.names("executor"):
        _unknown(src, ("executor", "kind"), "executor", kind, registry.names("executor"), registry.failure_note())
    cls = registry.get("executor", kind)
    options = {k: v for k, v in exp.executor.items() if k != "kind"}   # what run passes, see make_executor
    attempt(("executor",), lambda: check_params(f"executor {kind!r}", cls, options))
    check = getattr(cls, "check_options", None)
    if check is not None:
        attempt(("executor",), lambda: check(**options))
    return registry


def _drop_baselines(exp: Experiment, src: _Source, registry: Registry) -> None:
    """``best: all`` chooses among competitors only: systems whose arbiter is a baseline
    (``Arbiter.baseline``, e.g. the fixed ``table`` policy) are left out unless named."""
    base = {label for label, s in exp.systems.items()
            if getattr(registry.get("arbiter", s.arbiter), "baseline", False)}
    exp.baselines = frozenset(base)
    if not base:
        return
    for i, st in enumerate(exp.stages):
        entries = tuple(BestOf(tuple(a for a in e.among if a not in base), e.stage, e.by, True)
                        if isinstance(e, BestOf) and e.everyone else e for e in st.systems)
        for j, e in enumerate(entries):
            if isinstance(e, BestOf) and not e.among:
                src.fail(("stages", i, "systems", j, "best"), f"no system to choose from in stage {e.stage!r} "
                         f"(baseline systems are left out of 'best: all'; name them to include them)")
        exp.stages[i] = dataclasses.replace(st, systems=entries)
        exp.config["stages"][i]["systems"] = [e if isinstance(e, str) else {"best": list(e.among), "in": e.stage,
                                                                          "by": e.by} for e in entries]
    exp.fingerprint = fingerprint(exp.config)


def _check_delta(src: _Source, delta: float, sim: Any, explicit: bool, i: int, st: StageSpec) -> None:
    """The iteration length must be a whole number (>= 1) of the world's physics steps,
    as :class:`~arbiter_core.episode.Episode` requires; located at what set it."""
    dt = getattr(sim, "dt", None)
    if not isinstance(dt, (int, float)) or isinstance(dt, bool) or not dt > 0:
        return
    steps = delta / float(dt)
    if abs(steps - round(steps)) <= 1e-9 and round(steps) >= 1:
        return
    if explicit:
        path: Path_ = ("delta",)
    elif "dt" in st.world_options:
        path = ("stages", i, "world_options", "dt")
    else:
        path = ("stages", i, "world")
    src.fail(path, f"delta {delta:g} s (the iteration length) is not a multiple of the dt={float(dt):g} s "
             f"of world {st.world!r} in stage {st.name!r}")
