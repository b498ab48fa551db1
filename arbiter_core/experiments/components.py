"""An experiment checked against the registry: its plugins imported, every component
created with its parameters, every world opened once, every paratope's shape checked."""
from __future__ import annotations

import importlib
import json
import os
import sys
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.network import ImmuneNetwork, default_idiotope
from arbiter_core.registry import Registry, get_registry
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments.model import Experiment, StageSpec
from arbiter_core.experiments.paratopes import draw_generated
from arbiter_core.experiments.schema import Path_, Source, fail_unknown
from arbiter_core.episode import check_served
from arbiter_core.validation import is_finite_number
from arbiter_core.worldcheck import check_world


def experiment_registry(plugins: Iterable[str] = (), base_dir: str | os.PathLike | None = None) -> Registry:
    """The registry an experiment's runs use: the entry points plus its ``plugins``
    modules (:func:`~arbiter_core.registry.get_registry`, built once per process and per
    set of plugin modules).

    A module not importable from ``sys.path`` is looked for in ``base_dir`` (the
    config file's directory), which is then appended to ``sys.path``.
    """
    return get_registry(import_plugin(i, name, base_dir) for i, name in enumerate(plugins))


def import_plugin(i: int, name: str, base_dir: str | os.PathLike | None) -> Any:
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


def check_components(exp: Experiment, src: Source | None = None,
                     registry: Registry | None = None) -> Registry:
    """Check every name and parameter in ``exp`` against the registry: create the
    robot's components, every arbiter, open every world once, check paratope shapes."""
    src = src or Source(str(exp.path or "<config>"))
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
        fail_unknown(src, ("robot",), "robot", exp.robot, registry.names("robot"), registry.failure_note())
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
            fail_unknown(src, ("components", cname), f"component of robot {exp.robot!r}", cname, made)
    detector = made[spec.detector]
    N, L = len(spec.antibodies), len(detector.antigens)
    exp.antibodies, exp.antigens = tuple(spec.antibodies), tuple(detector.antigens)
    draw_generated(exp, (N, L))
    for pname, mat in exp.paratopes.items():
        if mat.shape != (N, L):
            where = ("paratopes", pname) if not exp.config["paratopes"][pname]["source"].startswith("builtin:") \
                else ("stages",)
            src.fail(where, f"paratope {pname} ({exp.config['paratopes'][pname]['source']}): expected a "
                     f"{N} x {L} matrix for robot {exp.robot!r}, got {mat.shape[0]} x {mat.shape[1]}")
    if exp.idiotope is None:
        attempt(("robot",), lambda: default_idiotope((N, L)))       # Table 3 fits 16 x 8 only
    elif exp.idiotope.shape != (N, L):
        src.fail(("idiotope",), f"expected a {N} x {L} matrix for robot {exp.robot!r}, "
                 f"got {exp.idiotope.shape[0]} x {exp.idiotope.shape[1]}")
    for label, s in exp.systems.items():
        path_ = ("systems", label, "arbiter")
        if s.arbiter not in registry.names("arbiter"):
            fail_unknown(src, path_, "arbiter", s.arbiter, registry.names("arbiter"), registry.failure_note())
        where = ("systems", label, "params") if s.params else path_
        arbiter = attempt(where, lambda s=s: registry.create("arbiter", s.arbiter, **s.params))
        attempt(where, lambda a=arbiter: a.reset(ImmuneNetwork(np.full((N, L), 0.5), exp.idiotope),
                                                 np.random.default_rng(0)))   # checks made on the network
        cls = registry.get("arbiter", s.arbiter)
        exp.uses_concentrations[label] = bool(getattr(cls, "uses_concentrations", False))
        exp.figures[label] = tuple(getattr(cls, "figures", ()) or ())
        if getattr(cls, "baseline", False):
            exp.baselines = exp.baselines | {label}
    check_worlds(exp, src, registry, spec, {n: made[n] for n in spec.sensors}, attempt)
    executor = exp.executor
    attempt(("executor", "kind") if executor.kind not in registry.names("executor") else ("executor",),
            lambda: executor.check(registry))
    return registry


def check_worlds(exp: Experiment, src: Source, registry: Registry, spec: Any, sensors: Mapping[str, Any],
                 attempt: Callable[[Path_, Callable[[], Any]], Any]) -> None:
    """Open every stage's world once (per world, options and time limit), check that the
    robot can do its task, that the world serves the robot's ``sensors`` and that delta is whole physics steps of it, and keep each stage's
    time limit and iteration length in ``exp.limits``."""
    opened: dict[tuple[str, str, float | None], float | None] = {}   # each world opened: its time limit
    delta = exp.delta if exp.delta is not None else spec.delta
    for i, st in enumerate(exp.stages):
        key = (st.world, json.dumps(st.world_options, sort_keys=True, default=str), st.time_limit)
        if key in opened:
            if opened[key] is not None:
                exp.limits[st.name] = (opened[key], delta)
            continue
        opts = dict(st.world_options)
        opts.setdefault("robot_radius", spec.radius)
        if st.time_limit is not None:
            opts["time_limit"] = st.time_limit
        sim = attempt(("stages", i, "world"), lambda w=st.world, o=opts: registry.open_world(w, **o))
        limit = st.time_limit if st.time_limit is not None else getattr(sim, "time_limit", None)
        opened[key] = float(limit) if isinstance(limit, (int, float)) and limit > 0 else None
        if opened[key] is not None:
            exp.limits[st.name] = (opened[key], delta)
        if callable(getattr(sim, "world_map", None)):   # the robot can do the world's task (worldcheck)
            attempt(("stages", i, "world"), lambda s=sim, r=opts["robot_radius"], w=st.world:
                    check_world(s.world_map(), r, where=f"world {w!r}, robot {exp.robot!r}: "))
        attempt(("stages", i, "world"), lambda s=sim, w=st.world: check_served(s, w, spec, sensors))
        check_delta(src, delta, sim, exp.delta is not None, i, st)


def check_delta(src: Source, delta: float, sim: Any, explicit: bool, i: int, st: StageSpec) -> None:
    """The iteration length must be a whole number (>= 1) of the world's physics steps,
    as :class:`~arbiter_core.episode.Episode` requires; located at what set it."""
    dt = getattr(sim, "dt", None)
    if not is_finite_number(dt) or not dt > 0:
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
