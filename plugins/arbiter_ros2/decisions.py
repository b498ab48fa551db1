"""Running the closed loop on a bag and writing its decisions: :func:`drive_bag`.

The output MCAP holds ``/cmd_vel`` (geometry_msgs/msg/Twist) at every ``dt`` of bag time,
the antibody's command, and ``/arbiter/state`` (std_msgs/msg/String, JSON) at every
iteration: the antigens presenting and the dominant one (Table 1), alpha (Eq. 6), the
chosen antibody, tau (the RL score of Eq. 14), S1 and the concentrations (Eq. 13).
Stamps are the input bag's own log times, so both files line up in Foxglove.
"""
from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from arbiter_core.episode import Episode, IterationRecord
from arbiter_core.registry import Registry, get_registry
from . import messages as m
from .bags import McapOut
from .drive import BagWorld, open_bag_world


@dataclass
class Drive:
    """What a drive decided: one record per iteration, the commands (t_ns, v, omega)."""

    world: BagWorld
    records: list[IterationRecord]
    commands: list[tuple[int, float, float]]
    antibodies: tuple[str, ...]
    antigens: tuple[str, ...]


def drive_bag(path: Any, *, arbiter: str = "idiotypic", params: Mapping[str, Any] | None = None,
              paratope: Any, seed: int = 0, robot: str,
              components: Mapping[str, Mapping[str, Any]] | None = None, topics: Mapping[str, str] | None = None,
              start: float | None = None, end: float | None = None, resample: bool = True,
              registry: Registry | None = None) -> Drive:
    """The episode loop (:class:`~arbiter_core.episode.Episode`) on the bag at ``path``."""
    reg = registry or get_registry()
    world = open_bag_world(path, robot=robot, components=components, topics=topics, resample=resample,
                           start=start, end=end, registry=reg)
    episode = Episode(world, arbiter, paratope, seed, robot=robot, arbiter_params=params,
                      components=components, registry=reg, notify=False)
    while not world.done:
        episode.step()
    return Drive(world, list(episode.trace), list(world.commands), episode.info.antibodies, episode.info.antigens)


def state_payload(drive: Drive, record: IterationRecord) -> dict[str, Any]:
    """The ``/arbiter/state`` JSON of one iteration."""
    ab, ag = drive.antibodies, drive.antigens
    return {"iteration": record.index, "time": record.time,
            "presenting": [ag[i] for i in record.presenting], "dominant": ag[record.dominant],
            "alpha": ab[record.alpha], "chosen": ab[record.chosen], "alpha_index": record.alpha,
            "chosen_index": record.chosen, "tau": record.tau, "stalled": record.stalled,
            "S1": None if record.S1 is None else list(record.S1),
            "concentrations": None if record.concentrations is None else list(record.concentrations)}


def write_decisions(drive: Drive, output: str | os.PathLike) -> dict[str, int]:
    """Write ``/cmd_vel`` and ``/arbiter/state`` to the MCAP file ``output``; counts per topic."""
    start = drive.world.inputs.start_ns
    with McapOut(output) as out:
        states = iter(drive.records)
        record = next(states, None)
        for t_ns, v, omega in drive.commands:
            while record is not None and start + int(round(record.time * 1e9)) <= t_ns:
                at = start + int(round(record.time * 1e9))
                out.write("/arbiter/state", m.TYPES["/arbiter/state"], at, m.state_message(state_payload(drive, record)))
                record = next(states, None)
            out.write("/cmd_vel", m.TYPES["/cmd_vel"], t_ns, m.twist(v, omega))
    return dict(out.counts)


def decisions_table(drive: Drive) -> np.ndarray:
    """(alpha, chosen, tau) per iteration, for comparing two drives."""
    return np.array([(r.alpha, r.chosen, r.tau) for r in drive.records], dtype=float).reshape(-1, 3)
