"""World factories, as the registry calls them: ``factory(**options)`` and
``loader(path, **options)`` return a fresh :class:`~arbiter_maze.sim.MazeSim`.

Options (all keyword): ``robot_radius`` (m, default 0.25), ``time_limit`` (s, default
1500), ``dt`` (s, default the world file's own or 0.1), ``actuation_noise`` (relative
standard deviation of v and omega, default 0).
"""
from __future__ import annotations

import functools
import os
from importlib import resources
from pathlib import Path
from typing import Any

from arbiter_core.registry import check_params

from .sim import MazeSim
from .world import load_yaml_world

WORLDS = resources.files(__package__) / "worlds"


def world_path(name: str) -> Path:
    """The shipped YAML file of world ``name`` (``M1``, ``M2``)."""
    return Path(str(WORLDS / f"{name}.yaml"))


def M1(*, robot_radius: float = 0.25, time_limit: float = 1500.0, dt: float | None = None,
       actuation_noise: float = 0.0) -> MazeSim:
    """The paper's maze M1 (rebuilt from its text)."""
    return MazeSim(load_yaml_world(world_path("M1")), robot_radius=robot_radius,
                   time_limit=time_limit, dt=dt, actuation_noise=actuation_noise)


def M2(*, robot_radius: float = 0.25, time_limit: float = 1500.0, dt: float | None = None,
       actuation_noise: float = 0.0) -> MazeSim:
    """The paper's maze M2 (rebuilt from its text)."""
    return MazeSim(load_yaml_world(world_path("M2")), robot_radius=robot_radius,
                   time_limit=time_limit, dt=dt, actuation_noise=actuation_noise)


def M1_mirror(*, robot_radius: float = 0.25, time_limit: float = 1500.0, dt: float | None = None,
              actuation_noise: float = 0.0) -> MazeSim:
    """M1 mirrored left to right (a maze no reading was chosen on)."""
    return MazeSim(load_yaml_world(world_path("M1-mirror")), robot_radius=robot_radius,
                   time_limit=time_limit, dt=dt, actuation_noise=actuation_noise)


def M1_small(*, robot_radius: float = 0.105, time_limit: float = 1500.0, dt: float | None = None,
             actuation_noise: float = 0.0) -> MazeSim:
    """M1 scaled by 0.42 for a robot of radius 0.105 m (a TurtleBot3 Burger)."""
    return MazeSim(load_yaml_world(world_path("M1-small")), robot_radius=robot_radius,
                   time_limit=time_limit, dt=dt, actuation_noise=actuation_noise)


def load_yaml_file(path: str | os.PathLike, **options: Any) -> MazeSim:
    """A simulation of the YAML world file ``path``."""
    check_params(f"world {os.fspath(path)!r}", MazeSim, options)
    return MazeSim(load_yaml_world(path), **options)


def load_stage_file(path: str | os.PathLike, **options: Any) -> MazeSim:
    """A simulation of the Player/Stage world file ``path`` (parsed once per process and
    modification time; its notes are warned about the first time)."""
    check_params(f"world {os.fspath(path)!r}", MazeSim, options)
    p = Path(path)
    return MazeSim(_stage_world(str(p.resolve()), p.stat().st_mtime_ns), **options)


@functools.lru_cache(maxsize=16)
def _stage_world(resolved: str, mtime: int):
    from .stage import load_stage_world

    return load_stage_world(resolved)
