"""One experiment file validated as an :class:`~arbiter_core.experiments.model.Experiment`.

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

:func:`experiment_from_data` checks the parsed file one section at a time (one
function each below) and then, with ``check``, every component against the registry
(:func:`~arbiter_core.experiments.components.check_components`). Reading a file, ``--set``
overrides and sweeps are :mod:`arbiter_core.experiments.loading`.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.registry import Registry
from arbiter_core.experiments.components import check_components
from arbiter_core.experiments.execution import ExecutorSettings, executor_section
from arbiter_core.experiments.model import METRICS, BestOf, Experiment, StageSpec, SystemSpec, fingerprint
from arbiter_core.experiments.paratopes import (BUILTIN_PARATOPES, expand_glob, generated_set, is_glob,
                                                load_builtin_paratope, matrix_hash, natural_key, read_matrix)
from arbiter_core.experiments.report_keys import report_section
from arbiter_core.experiments.schema import (INSIDE_ITSELF, Path_, Source, fail_unknown, integer_field, mapping_field,
                                             name_field, number_field, params_field, string_field)
from arbiter_core.validation import is_number, kind_of
from arbiter_core.errors import ArbiterInputError, did_you_mean

TOP_KEYS = ("name", "description", "seed", "robot", "time_limit", "delta", "p_max", "plugins",
            "components", "paratopes", "idiotope", "systems", "reference", "stages", "executor", "report",
            "sweep", "replications")
#: The longest time limit (s) of a run: 10^9 s of simulated time, 30 years (at the closed-loop
#: benchmark's 380 µs per 0.5 s iteration, 24 years of CPU for one run); beyond it the estimate
#: of a plan's iterations and time is not a number.
MAX_TIME_LIMIT = 1e9
STAGE_KEYS = ("name", "world", "systems", "runs", "time_limit", "world_options")
SYSTEM_KEYS = ("arbiter", "params", "description")
BEST_KEYS = ("best", "in", "by")


def p_max_field(src: Source, value: Any, path: Path_) -> float:
    """The upper clamp of Eq. 14: a number in (0, 1], or ``.inf`` for Eq. 14 as printed (no clamp)."""
    if is_number(value) and value == math.inf:
        return float(value)
    if not is_number(value) or not 0 < value <= 1:
        src.fail(path, f"expected a number in (0, 1] or .inf, got {kind_of(value)} {value!r}")
    return float(value)


@dataclass
class ParatopeSets:
    """The ``paratopes`` section: where each name comes from, the matrices read so far
    and the generated sets' entries (drawn later, with the robot's shape)."""

    sources: dict[str, str]
    matrices: dict[str, np.ndarray] = field(default_factory=dict)
    generated: dict[str, dict[str, Any]] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)


def unordered_keys(mapping: Mapping[Any, Any]) -> tuple[Any, Any] | None:
    """Two keys of ``mapping`` that cannot be ordered (a number and a name), or None."""
    keys = list(mapping)
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            try:
                a < b  # noqa: B015 - only whether they compare
            except TypeError:
                return a, b
    return None


def check_tree(src: Source, data: Any, path: Path_ = (), inside: frozenset = frozenset(),
               done: set | None = None) -> None:
    """Every mapping's keys of one kind, all numbers or all names (keys that cannot be ordered
    mean a key misspelt or misread), and no value inside itself (a YAML alias in its own
    anchor, ``&a [*a]``): one line naming where. Each value shared through aliases is walked once."""
    done = set() if done is None else done
    if not isinstance(data, (dict, list)) or id(data) in done:
        return
    if id(data) in inside:
        src.fail(path, INSIDE_ITSELF)
    if isinstance(data, dict):
        try:
            sorted(data)
        except TypeError:
            a, b = unordered_keys(data) or (None, None)
            src.fail(path, f"keys of different kinds, {kind_of(a)} {a!r} and {kind_of(b)} {b!r}: expected keys of "
                           "one kind (all numbers or all names)")
    for k, v in (data.items() if isinstance(data, dict) else enumerate(data)):
        check_tree(src, v, (*path, k), inside | {id(data)}, done)
    done.add(id(data))


def experiment_from_data(data: Any, src: Source, *, base_dir: Path | None = None,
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
    check_tree(src, data)
    top = mapping_field(src, data, (), TOP_KEYS, required=("systems", "stages"))
    settings = scalar_settings(src, top, default_name)
    paratopes = paratope_section(src, top.get("paratopes"), base_dir, settings["p_max"])
    idiotope = idiotope_section(src, top.get("idiotope"), base_dir)
    systems = systems_section(src, top["systems"])
    reference = reference_of(src, top, systems)
    stages = stages_section(src, top["stages"], settings["time_limit"], paratopes.sources, systems, reference)
    executor = executor_section(src, top.get("executor"))
    report = report_section(src, top.get("report"), systems, stages)
    load_used_paratopes(src, paratopes, stages, settings["p_max"])
    config = normalized_config(settings, top, paratopes, idiotope, systems, reference, stages, executor, report)
    exp = Experiment(name=settings["name"], path=path, config=config, seed=settings["seed"],
                     robot=settings["robot"], delta=settings["delta"], p_max=settings["p_max"],
                     plugins=settings["plugins"], components=settings["components"], paratopes=paratopes.matrices,
                     idiotope=idiotope, systems=systems, reference=reference, stages=stages,
                     executor=ExecutorSettings.of(executor), report=report, fingerprint=fingerprint(config),
                     base_dir=Path(base_dir).resolve())
    if check:
        check_components(exp, src, registry)
    return exp


def scalar_settings(src: Source, top: Mapping[str, Any], default_name: str) -> dict[str, Any]:
    """name, seed, robot, time_limit, delta, p_max, plugins and components."""
    name = name_field(src, top["name"], ("name",)) if "name" in top else default_name
    seed = integer_field(src, top.get("seed", 0), ("seed",), minimum=0)
    if "robot" not in top:
        src.fail((), "missing required key 'robot': the registered robot that runs the experiment "
                     "('arbiter plugins' lists the robots)")
    robot = string_field(src, top["robot"], ("robot",))
    time_limit = delta = None
    if top.get("time_limit") is not None:
        time_limit = number_field(src, top["time_limit"], ("time_limit",), positive=True, maximum=MAX_TIME_LIMIT)
    if top.get("delta") is not None:
        delta = number_field(src, top["delta"], ("delta",), positive=True)
    p_max = p_max_field(src, top.get("p_max", 1.0), ("p_max",))
    plugin_list = top.get("plugins") or []
    if not isinstance(plugin_list, list):
        src.fail(("plugins",), f"expected a list of importable module names, got {kind_of(plugin_list)}")
    plugins = tuple(string_field(src, m, ("plugins", i)) for i, m in enumerate(plugin_list))
    component_params = top.get("components") or {}
    if not isinstance(component_params, dict):
        src.fail(("components",), f"expected a mapping of component name -> parameters, got {kind_of(component_params)}")
    components = {str(k): params_field(src, v, ("components", k)) for k, v in component_params.items()}
    return {"name": name, "seed": seed, "robot": robot, "time_limit": time_limit, "delta": delta,
            "p_max": p_max, "plugins": plugins, "components": components}


def paratope_section(src: Source, raw: Any, base_dir: Path, p_max: float) -> ParatopeSets:
    """``paratopes``: the built-ins plus CSV files named in the file plus generated sets."""
    raw = raw or {}
    if not isinstance(raw, dict):
        src.fail(("paratopes",), f"expected a mapping of name -> CSV file or generated set, got {kind_of(raw)}")
    sets = ParatopeSets({n: f"builtin:{n}" for n in BUILTIN_PARATOPES}, raw=raw)
    for key, value in raw.items():
        if isinstance(value, dict):
            members = generated_set(src, key, value, p_max)
            for pname in members:
                if pname in sets.generated:
                    src.fail(("paratopes", key), f"generated paratope {pname} clashes with generated set "
                             f"{sets.generated[pname]['source'].removeprefix('random:')!r}", key=True)
            sets.generated.update(members)
    for key, value in raw.items():
        if not isinstance(value, dict):
            read_paratope_file(src, sets, key, value, base_dir)
    for pname, entry in sets.generated.items():
        if pname in sets.sources:  # a built-in name (file names were checked above)
            src.fail(("paratopes", entry["source"].removeprefix("random:")), f"generated paratope {pname} "
                     f"clashes with the built-in paratope {pname}; choose another prefix", key=True)
        sets.sources[pname] = entry["source"]
    return sets


def read_paratope_file(src: Source, sets: ParatopeSets, key: Any, file: Any, base_dir: Path) -> None:
    """One ``name: FILE.csv`` entry of ``paratopes``, read into ``sets``."""
    pname = name_field(src, key, ("paratopes", key))
    if pname in sets.generated:
        src.fail(("paratopes", key), f"paratope name {pname!r} clashes with generated set "
                 f"{sets.generated[pname]['source'].removeprefix('random:')!r}", key=True)
    if not isinstance(file, str) or not file:
        src.fail(("paratopes", key), f"expected a CSV file or {{random: {{count, seed, low, high}}}}, "
                 f"got {kind_of(file)} {file!r}")
    try:
        sets.matrices[pname] = read_matrix(resolve(base_dir, file))
    except ArbiterInputError as exc:
        src.fail(("paratopes", key), str(exc))
    sets.sources[pname] = file


def resolve(base_dir: Path, file: str) -> Path:
    """A file named in the config: relative to the config's directory unless absolute."""
    return Path(file) if Path(file).is_absolute() else base_dir / file


def idiotope_section(src: Source, raw: Any, base_dir: Path) -> np.ndarray | None:
    """``idiotope``: a CSV file, or None for the robot's default (Table 3)."""
    if raw is None:
        return None
    file = string_field(src, raw, ("idiotope",))
    try:
        return read_matrix(resolve(base_dir, file))
    except ArbiterInputError as exc:
        src.fail(("idiotope",), str(exc))


def systems_section(src: Source, raw: Any) -> dict[str, SystemSpec]:
    """``systems``: label -> arbiter name, or ``{arbiter, params, description}``."""
    if not isinstance(raw, dict) or not raw:
        src.fail(("systems",), f"expected a non-empty mapping of label -> arbiter, got {kind_of(raw)}")
    systems: dict[str, SystemSpec] = {}
    for key, value in raw.items():
        where = ("systems", key)
        label = name_field(src, key, where)
        if isinstance(value, str):
            systems[label] = SystemSpec(label, value, {})
            continue
        entry = mapping_field(src, value, where, SYSTEM_KEYS, required=("arbiter",))
        systems[label] = SystemSpec(label, string_field(src, entry["arbiter"], where + ("arbiter",)),
                                    params_field(src, entry.get("params"), where + ("params",)))
    return systems


def reference_of(src: Source, top: Mapping[str, Any], systems: Mapping[str, SystemSpec]) -> str:
    """``reference``: the system Table 6 compares against (default: the first idiotypic one)."""
    if "reference" in top:
        reference = name_field(src, top["reference"], ("reference",))
        if reference not in systems:
            fail_unknown(src, ("reference",), "system", reference, systems)
        return reference
    return next((s.label for s in systems.values() if s.arbiter == "idiotypic"), next(iter(systems)))


def stages_section(src: Source, raw: Any, time_limit: float | None, paratope_sources: Mapping[str, str],
                   systems: dict[str, SystemSpec], reference: str) -> list[StageSpec]:
    """``stages``: a non-empty list, each stage checked by :func:`stage_of`."""
    if not isinstance(raw, list) or not raw:
        src.fail(("stages",), f"expected a non-empty list of stages, got {kind_of(raw)}")
    stages: list[StageSpec] = []
    for i, item in enumerate(raw):
        stage = stage_of(src, item, i, time_limit, paratope_sources, systems, reference, stages)
        if stage.name in {s.name for s in stages}:
            src.fail(("stages", i, "name"), f"duplicate stage name {stage.name!r}")
        stages.append(stage)
    return stages


def stage_of(src: Source, item: Any, i: int, time_limit: float | None, paratope_sources: Mapping[str, str],
             systems: dict[str, SystemSpec], reference: str, earlier: list[StageSpec]) -> StageSpec:
    """One stage: name, world, time limit, world options, runs and systems."""
    where = ("stages", i)
    stage = mapping_field(src, item, where, STAGE_KEYS, required=("world", "systems", "runs"))
    name = name_field(src, stage.get("name", f"stage{i + 1}"), where + ("name",))
    world = string_field(src, stage["world"], where + ("world",))
    limit = time_limit
    if stage.get("time_limit") is not None:
        limit = number_field(src, stage["time_limit"], where + ("time_limit",), positive=True, maximum=MAX_TIME_LIMIT)
    world_options = params_field(src, stage.get("world_options"), where + ("world_options",))
    runs = stage["runs"]
    if not isinstance(runs, dict) or not runs:
        src.fail(where + ("runs",), f"expected a mapping of paratope -> replicates, e.g. "
                 f"{{D1: 6, D2: 6}}, got {kind_of(runs)}")
    replicates = stage_runs(src, runs, where + ("runs",), paratope_sources)
    listed = stage["systems"]
    if not isinstance(listed, list) or not listed:
        src.fail(where + ("systems",), f"expected a non-empty list of system labels, got {kind_of(listed)}")
    entries: list[str | BestOf] = []
    for j, entry in enumerate(listed):
        entry_path = where + ("systems", j)
        if isinstance(entry, dict):
            entries.append(best_of(src, entry, entry_path, earlier, systems, reference))
            continue
        label = name_field(src, entry, entry_path)
        if label not in systems:
            fail_unknown(src, entry_path, "system", label, systems)
        if label in entries:
            src.fail(entry_path, f"system {label!r} listed twice in this stage")
        entries.append(label)
    return StageSpec(name, world, tuple(entries), replicates, limit, world_options)


def load_used_paratopes(src: Source, sets: ParatopeSets, stages: list[StageSpec], p_max: float) -> None:
    """Load every built-in paratope a stage uses (generated ones are drawn in
    :func:`check_components`) and check every matrix's values lie in [0, p_max]."""
    for stage in stages:
        for pname in stage.runs:
            if pname not in sets.matrices and pname not in sets.generated:
                sets.matrices[pname] = load_builtin_paratope(pname)
    for pname, mat in sets.matrices.items():
        if mat.ndim != 2:
            src.fail(("paratopes", pname), "expected a 2-D matrix")
        if not np.all(np.isfinite(mat)) or mat.min() < 0 or mat.max() > p_max:
            src.fail(("paratopes", pname) if pname in sets.raw else ("stages",),
                     f"paratope {pname} ({sets.sources[pname]}): expected values in [0, {p_max:g}], "
                     f"found {mat.min():g} .. {mat.max():g}")


def normalized_config(settings: Mapping[str, Any], top: Mapping[str, Any], sets: ParatopeSets,
                      idiotope: np.ndarray | None, systems: Mapping[str, SystemSpec], reference: str,
                      stages: list[StageSpec], executor: dict[str, Any], report: dict[str, Any]) -> dict[str, Any]:
    """The configuration with every default filled in, as ``experiment.json`` records it."""
    names = sorted([*sets.matrices, *sets.generated], key=natural_key)
    return {
        "name": settings["name"], "description": top.get("description"), "seed": settings["seed"],
        "robot": settings["robot"], "time_limit": settings["time_limit"], "delta": settings["delta"],
        "p_max": settings["p_max"], "plugins": list(settings["plugins"]), "components": settings["components"],
        "paratopes": {n: sets.generated[n] if n in sets.generated else
                      {"source": sets.sources[n], "sha256": matrix_hash(sets.matrices[n])} for n in names},
        "idiotope": None if idiotope is None else {"source": top["idiotope"], "sha256": matrix_hash(idiotope)},
        "systems": {s.label: {"arbiter": s.arbiter, "params": s.params} for s in systems.values()},
        "reference": reference,
        "stages": [{"name": s.name, "world": s.world, "world_options": s.world_options,
                    "time_limit": s.time_limit, "runs": s.runs,
                    "systems": [e if isinstance(e, str) else {"best": list(e.among), "in": e.stage, "by": e.by}
                                for e in s.systems]} for s in stages],
        "executor": executor, "report": report,
    }


def stage_runs(src: Source, runs_raw: dict, path: Path_, paratope_sources: Mapping[str, str]) -> dict[str, int]:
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
            pname = name_field(src, pkey, kpath)
            if pname not in paratope_sources:
                members = [n for n, source in paratope_sources.items() if source == f"random:{pname}"]
                if members:
                    src.fail(kpath, f"{pname!r} is a generated set; name its paratopes "
                             f"({members[0]} .. {members[-1]}) or a glob such as {pname + '*'!r}", key=True)
                fail_unknown(src, kpath, "paratope", pname, paratope_sources)
            names = [pname]
        replicates = integer_field(src, count, kpath, minimum=1)
        for pname in names:
            if pname in runs:
                src.fail(kpath, f"paratope {pname} is already named by {named_by[pname]!r} in these runs", key=True)
            runs[pname], named_by[pname] = replicates, str(pkey)
    return runs



def best_of(src: Source, entry: dict, path: Path_, stages: list[StageSpec],
             systems: dict[str, SystemSpec], reference: str) -> BestOf:
    m = mapping_field(src, entry, path, BEST_KEYS, required=("best",))
    if not stages:
        src.fail(path, "'best' needs an earlier stage to choose from; this is the first stage")
    if "in" in m:
        sname = name_field(src, m["in"], path + ("in",))
        ref = next((s for s in stages if s.name == sname), None)
        if ref is None:
            fail_unknown(src, path + ("in",), "earlier stage", sname, [s.name for s in stages])
    else:
        ref = stages[-1]
    static = [e for e in ref.systems if isinstance(e, str)]
    among_raw = m["best"]
    if among_raw == "all":
        among = [e for e in static if e != reference]
    elif isinstance(among_raw, list) and among_raw:
        among = []
        for k, label in enumerate(among_raw):
            label = name_field(src, label, path + ("best", k))
            if label not in systems:
                fail_unknown(src, path + ("best", k), "system", label, systems)
            if label not in static:
                src.fail(path + ("best", k), f"system {label!r} is not run in stage {ref.name!r} "
                         f"(its systems: {', '.join(static)})")
            among.append(label)
    else:
        src.fail(path + ("best",), f"expected 'all' or a non-empty list of system labels, got {kind_of(among_raw)}")
    if not among:
        src.fail(path + ("best",), f"no system to choose from in stage {ref.name!r}")
    by = m.get("by", "F")
    if by not in METRICS:
        src.fail(path + ("by",), f"unknown metric {by!r}{did_you_mean(str(by), METRICS)} "
                 f"expected one of: {', '.join(METRICS)}")
    return BestOf(tuple(dict.fromkeys(among)), ref.name, by, named=among_raw != "all")


