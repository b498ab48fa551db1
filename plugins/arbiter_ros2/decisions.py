"""Running the closed loop on a bag and writing its decisions: :func:`drive_bag`.

The output MCAP holds ``/cmd_vel`` (geometry_msgs/msg/Twist) at every ``dt`` of bag time,
the antibody's command, and ``/arbiter/state`` (std_msgs/msg/String, JSON) at every
iteration, with the fields ``arbiter export`` writes (:data:`~.messages.STATE_FIELDS`).
Stamps are the input bag's own log times, so both files line up in Foxglove. A bag driven
in several windows (gaps left out, ``skip_gaps``) runs one episode per window, the paratope
learnt in one carried into the next (the concentrations start afresh, as after any reset).
"""
from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from arbiter_core.episode import Episode, IterationRecord
from arbiter_core.interfaces import Arbiter
from arbiter_core.registry import Registry, get_registry

from . import messages as m
from .bags import McapOut
from .drive import BagWorldCore, bag_world, open_bag, real_components
from .frames import BASE_FRAME
from .inputs import MAX_GAP


@dataclass
class Drive:
    """What a drive decided: per window of bag time, its world and one record per iteration;
    the commands (t_ns, v, omega) of all of them; the notes on what the bag lacked."""

    windows: list[tuple[BagWorldCore, list[IterationRecord]]]
    antibodies: tuple[str, ...]
    antigens: tuple[str, ...]
    notes: list[str] = field(default_factory=list)

    @property
    def records(self) -> list[IterationRecord]:
        return [r for _, records in self.windows for r in records]

    @property
    def commands(self) -> list[tuple[int, float, float]]:
        return [c for world, _ in self.windows for c in world.commands]

    @property
    def world(self) -> BagWorldCore:
        return self.windows[0][0]

    @property
    def seconds(self) -> float:
        """Bag time driven (s)."""
        return sum(world.time_limit for world, _ in self.windows)


def drive_bag(path: Any, *, robot: str, arbiter: str | Arbiter = "idiotypic", params: Mapping[str, Any] | None = None,
              paratope: Any, seed: int = 0, components: Mapping[str, Mapping[str, Any]] | None = None,
              topics: Mapping[str, str | None] | None = None, start: float | None = None,
              end: float | None = None, resample: bool = True, max_gap: float = MAX_GAP, skip_gaps: bool = False,
              noise: bool = False, laser_pose: Any = None, laser_frame: str | None = None,
              base_frame: str = BASE_FRAME, registry: Registry | None = None, warn: Any = None) -> Drive:
    """The episode loop (:class:`~arbiter_core.episode.Episode`) on the bag at ``path`` for
    ``robot``; the options are :func:`~.drive.open_bag`'s."""
    reg = registry or get_registry()
    inputs, robot_in = open_bag(path, robot=robot, components=components, topics=topics, resample=resample,
                                start=start, end=end, max_gap=max_gap, skip_gaps=skip_gaps, noise=noise,
                                laser_pose=laser_pose, laser_frame=laser_frame, base_frame=base_frame,
                                registry=reg, warn=warn)
    comps = real_components(reg, robot, components, noise)
    windows, P, info = [], paratope, None
    for k, window in enumerate(inputs.windows):
        world = bag_world(inputs, window, robot_in)
        episode = Episode(world, arbiter, P, seed + k, robot=robot, arbiter_params=params, components=comps,
                          registry=reg, notify=False, absent=inputs.absent)
        while not world.done:
            episode.step()
        windows.append((world, list(episode.trace)))
        P = episode.network.paratope.copy() if episode.network is not None else P
        info = episode.info
    return Drive(windows, info.antibodies, info.antigens, list(inputs.notes))


def state_payload(drive: Drive, record: IterationRecord) -> dict[str, Any]:
    """The ``/arbiter/state`` JSON of one iteration."""
    return m.state_payload(iteration=record.index, time=record.time, presenting=record.presenting,
                           dominant=record.dominant, alpha=record.alpha, chosen=record.chosen, tau=record.tau,
                           stalled=record.stalled, collided=record.collided, S1=record.S1,
                           concentrations=record.concentrations, antibodies=drive.antibodies,
                           antigens=drive.antigens)


def write_decisions(drive: Drive, output: str | os.PathLike) -> dict[str, int]:
    """Write ``/cmd_vel`` and ``/arbiter/state`` to the MCAP file ``output``; counts per topic."""
    with McapOut(output) as out:
        for world, records in drive.windows:
            states = iter(records)
            record = next(states, None)
            for t_ns, v, omega in world.commands:
                while record is not None and world.start_ns + int(round(record.time * 1e9)) <= t_ns:
                    at = world.start_ns + int(round(record.time * 1e9))
                    out.write("/arbiter/state", m.TYPES["/arbiter/state"], at,
                              m.state_message(state_payload(drive, record)))
                    record = next(states, None)
                out.write("/cmd_vel", m.TYPES["/cmd_vel"], t_ns, m.twist(v, omega))
    return dict(out.counts)


def decisions_table(drive: Drive) -> np.ndarray:
    """(alpha, chosen, tau) per iteration, for comparing two drives."""
    return np.array([(r.alpha, r.chosen, r.tau) for r in drive.records], dtype=float).reshape(-1, 3)
