"""Replications: the whole protocol of a file run K times, from K derived seeds, into one directory.

A file's optional ``replications: K`` (an integer >= 1) runs its stages once per
replication k = 0 .. K-1, each from its own seed :func:`replication_seed` (the file's
``seed`` and k), with everything else as written: the same systems, stages, paratopes
and readings. Each replication is an :class:`~arbiter_core.experiments.model.Experiment`
whose ``cell`` is ``{"replication": k}``, so its run ids start with ``replication=k/``,
its runs' seeds derive from its own seed and its cell, a later stage's ``best`` entry is
chosen from its own earlier stage, and a stopped run resumes like any other. The report
(:mod:`arbiter_core.views.replication_report`) reads them as a distribution over seeds.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from arbiter_core.experiments.config import experiment_from_data
from arbiter_core.experiments.model import fingerprint
from arbiter_core.experiments.schema import Source, integer_field
from arbiter_core.experiments.sweep import Axis, Sweep, cell_id

#: The key of a replication in its experiment's ``cell`` and in cell ids (``replication=3``).
AXIS = "replication"
#: The most replications a file may ask for.
MAX_REPLICATIONS = 10_000


def replication_seed(seed: int, k: int) -> int:
    """Replication k's seed: a stable 63-bit hash of the file's seed and k."""
    digest = hashlib.sha256(json.dumps([seed, AXIS, k]).encode()).digest()
    return int.from_bytes(digest[:8], "little") & (2**63 - 1)


@dataclass
class Replications(Sweep):
    """K runs of one protocol (a :class:`~arbiter_core.experiments.sweep.Sweep` over the seed,
    planned, run and resumed as one): ``cells`` holds the replications in order."""

    count: int = 1
    base_seed: int = 0

    @property
    def baselines(self) -> frozenset[str]:
        """The file's baseline systems (every replication has the same)."""
        return self.base.baselines

    @property
    def seeds(self) -> dict[int, int]:
        """Each replication's seed, by its index."""
        return {int(c.cell[AXIS]): c.seed for c in self.cells}

    @property
    def fingerprint(self) -> str:
        key = {"replications": self.count, "base": self.base.fingerprint, "seed": self.base_seed}
        return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:20]

    @property
    def config(self) -> dict[str, Any]:
        """What ``experiment.json`` records: the number of replications, their seeds, the file's
        normalized configuration (``base``, with the file's own seed) and, as a sweep's, one
        entry per replication (``cells``) so that each record's configuration can be read back."""
        base = {**self.base.config, "seed": self.base_seed}
        shared = ("name", "description", "executor", "report")
        return {**{k: base.get(k) for k in shared}, "replications": self.count,
                "seeds": {str(k): s for k, s in self.seeds.items()}, "base": base,
                "cells": [{"id": cell_id(c.cell), "cell": c.cell, "uses_concentrations": dict(c.uses_concentrations),
                           "config": {k: v for k, v in c.config.items() if k not in shared}} for c in self.cells]}


def replications_from_data(data: Mapping[str, Any], src: Source, **kwargs: Any) -> Replications:
    """Validate a parsed file with a ``replications`` key: the file without it, then one
    experiment per replication with its own seed (``kwargs`` as for
    :func:`~arbiter_core.experiments.config.experiment_from_data`)."""
    count = integer_field(src, data["replications"], (AXIS + "s",), minimum=1)
    if count > MAX_REPLICATIONS:
        src.fail((AXIS + "s",), f"expected at most {MAX_REPLICATIONS} replications, got {count}")
    if data.get("sweep") is not None:
        src.fail(("sweep",), "a file runs either a sweep or replications, not both; "
                 "sweep the replications' file or replicate one cell", key=True)
    base_data = {k: v for k, v in data.items() if k != AXIS + "s"}
    first = experiment_from_data(base_data, src, **kwargs)
    seeds = [replication_seed(first.seed, k) for k in range(count)]
    reps = Replications(first.name, kwargs.get("path"), [Axis(AXIS, "seed", tuple(seeds))], count=count,
                        base_seed=first.seed)
    for k, seed in enumerate(seeds):
        config = {**first.config, "seed": seed}
        reps.cells.append(dataclasses.replace(first, seed=seed, config=config, fingerprint=fingerprint(config),
                                              cell={AXIS: k}))
    return reps
