"""arbiter_core: behaviour arbitration for mobile robots, the small core.

The embedding API::

    import numpy as np, arbiter_core as ac
    arb = ac.create_arbiter("idiotypic", b=80, k1=0.65, k2=0.05)
    net = ac.ImmuneNetwork(paratope=P, idiotope=ac.TABLE3_IDIOTOPE)
    sel = arb.select(net, ac.Presentation(presenting={3, 7}, dominant=7), rng=np.random.default_rng(0))
    ac.reinforce(net, sel, dominant=7, tau=0.1)
"""
from __future__ import annotations

from typing import Any

from .errors import (ArbiterError, ArbiterInputError, DuplicateComponentError, PluginError,
                     UnknownComponentError)
from .episode import run_episode
from .hookspecs import hookimpl
from .immune import Match, idiotypic_step, matching, ranked, reinforce, strength_of_match
from .interfaces import (AntigenDetector, Antibody, Arbiter, IterationOutcome, Readings,
                         Reinforcer, RobotSpec, Sensor)
from .network import TABLE3_IDIOTOPE, ImmuneNetwork, Presentation, Selection
from .registry import Registry, get_registry, registry_from_plugins, set_registry

__version__ = "0.1.0"


def create_arbiter(name: str, **params: Any) -> Arbiter:
    """An arbiter by registered name, its parameters validated."""
    return get_registry().create("arbiter", name, **params)


def create(kind: str, name: str, **params: Any) -> Any:
    """Any registered component by kind ("sensor", "antibody", ...) and name."""
    return get_registry().create(kind, name, **params)


__all__ = [
    "ArbiterError", "ArbiterInputError", "DuplicateComponentError", "PluginError",
    "UnknownComponentError", "hookimpl", "idiotypic_step", "ranked", "reinforce",
    "strength_of_match", "AntigenDetector", "Antibody", "Arbiter", "IterationOutcome",
    "Readings", "Reinforcer", "RobotSpec", "Sensor", "TABLE3_IDIOTOPE", "ImmuneNetwork",
    "Presentation", "Selection", "Match", "matching", "Registry", "get_registry", "registry_from_plugins",
    "set_registry", "create_arbiter", "create", "run_episode",
]
