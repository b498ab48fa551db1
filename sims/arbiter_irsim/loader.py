"""``irsim:<world>``: the registry's loader for the IR-SIM scheme.

Options (all keyword): ``robot_radius`` (m, default 0.25), ``time_limit`` (s, default 1500),
``dt`` (s, default the inner world's own step), and the lidar's ``lidar_beams`` (181),
``lidar_fov`` (degrees, 180), ``lidar_range`` (m, 8.0), ``lidar_offset`` ((x, y) on the robot,
m, (0.15, 0): the Pioneer laser's mount).
"""
from __future__ import annotations

import math
from typing import Any

from arbiter_core.errors import ArbiterInputError
from arbiter_core.registry import get_registry
from arbiter_core.validation import check_count, check_number

from .extra import require_irsim
from .scene import SCHEME, LidarSpec


def open_irsim_world(inner: str, *, robot_radius: float = 0.25, time_limit: float = 1500.0,
                     dt: float | None = None, lidar_beams: int = 181, lidar_fov: float = 180.0,
                     lidar_range: float = 8.0, lidar_offset: Any = (0.15, 0.0)):
    """An :class:`~arbiter_irsim.sim.IRSimWorld` of the world ``inner`` (a registered
    name or a world file the registry opens)."""
    label = f"world {SCHEME}{inner}"
    if not inner:
        raise ArbiterInputError(f"{label!r}: expected a world after {SCHEME!r}, e.g. {SCHEME}M1")
    if inner.lower().startswith(SCHEME):
        raise ArbiterInputError(f"{label!r}: {SCHEME!r} given twice")
    require_irsim()
    from .sim import IRSimWorld

    base = get_registry().open_world(inner)
    try:
        ox, oy = (check_number("lidar_offset", v) for v in lidar_offset)
    except (TypeError, ValueError):
        raise ArbiterInputError(f"{label}: lidar_offset: expected an (x, y) pair in metres, "
                                f"got {lidar_offset!r}") from None
    lidar = LidarSpec(beams=check_count("lidar_beams", lidar_beams, 1),
                      fov=math.radians(check_number("lidar_fov", lidar_fov, low=0.0, high=360.0, strict_low=True)),
                      max_range=check_number("lidar_range", lidar_range, low=0.0, strict_low=True),
                      offset=(ox, oy))
    return IRSimWorld(base.world_map(), name=f"{SCHEME}{getattr(base, 'name', inner)}",
                      dt=float(base.dt) if dt is None else dt, time_limit=time_limit,
                      robot_radius=robot_radius, lidar=lidar)
