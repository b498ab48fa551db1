"""Drawing a world (and trajectories through it) with matplotlib.

Uses only the core's :class:`~arbiter_core.protocols.WorldMap`, so it draws any
simulator's worlds. Figures are made on the Agg canvas directly: no pyplot, no global
backend switch, safe in worker processes and without a display.

Typical use (what ``arbiter render WORLD -o map.png`` does)::

    from arbiter_core.views.plotting import render_world
    render_world(registry.open_world("M1").world_map(), "map.png")
"""
from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.protocols import WorldMap

WALL_COLOR = "black"
OBSTACLE_COLOR = "0.55"
MARKER_COLOR = "cyan"
DOOR_COLOR = "tab:blue"
START_COLOR = "tab:red"


def draw_world(ax: Any, world_map: WorldMap, *, trajectories: Sequence[tuple[str, Any]] | None = None,
               title: str | None = None, show_start: bool = True, label_doors: bool = True,
               margin: float = 0.3) -> Any:
    """Draw ``world_map`` on matplotlib axes ``ax``: walls, obstacles, doors (their
    crossing lines dashed, their marker squares cyan), the start pose, and optional
    ``trajectories`` (``(label, xy)`` pairs, xy an ``K x 2`` array) over it."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.patches import Circle, FancyArrow

    walls = np.asarray(world_map.walls, dtype=float).reshape(-1, 2, 2)
    if len(world_map.obstacles):
        ax.add_collection(PolyCollection([np.asarray(p, dtype=float) for p in world_map.obstacles],
                                         facecolors=OBSTACLE_COLOR, edgecolors="0.3", linewidths=0.4,
                                         zorder=1))
    if len(walls):
        ax.add_collection(LineCollection(walls, colors=WALL_COLOR, linewidths=2.0, zorder=3,
                                         capstyle="projecting"))
    for i, door in enumerate(world_map.doors):
        line = np.asarray(door.line, dtype=float)
        ax.plot(line[:, 0], line[:, 1], linestyle="--", color=DOOR_COLOR, linewidth=1.0, zorder=2)
        ax.add_collection(PolyCollection([np.asarray(door.marker, dtype=float)], facecolors=MARKER_COLOR,
                                         edgecolors="teal", linewidths=0.8, zorder=4))
        if label_doors:
            c = np.asarray(door.marker, dtype=float).mean(axis=0)
            ax.annotate(str(i + 1), c, xytext=(4, 4), textcoords="offset points", fontsize=8,
                        color="teal", zorder=6)
    if show_start:
        x, y, th = world_map.start
        r = world_map.robot_radius
        ax.add_patch(Circle((x, y), r, facecolor="none", edgecolor=START_COLOR, linewidth=1.5, zorder=5))
        ax.add_patch(FancyArrow(x, y, 1.6 * r * math.cos(th), 1.6 * r * math.sin(th), width=0.02,
                                head_width=0.6 * r, length_includes_head=True, color=START_COLOR,
                                zorder=5))
    for label, xy in trajectories or ():
        pts = np.asarray(xy, dtype=float)
        if pts.ndim != 2 or pts.shape[1] < 2:
            raise ArbiterInputError(f"trajectory {label!r}: expected a K x 2 array of (x, y), got shape {pts.shape}")
        ax.plot(pts[:, 0], pts[:, 1], linewidth=1.0, label=str(label), zorder=4.5)
    x0, y0, x1, y1 = world_map.bounds
    ax.set_xlim(x0 - margin, x1 + margin)
    ax.set_ylim(y0 - margin, y1 + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if trajectories:
        ax.legend(loc="upper right", fontsize=8, framealpha=0.8)
    if title is not None:
        ax.set_title(title)
    return ax


def render_world(world_map: WorldMap, path: str | os.PathLike,
                 trajectories: Sequence[tuple[str, Any]] | None = None,
                 title: str | None = None, *, dpi: int = 120, width: float = 8.0) -> str:
    """Draw ``world_map`` (and ``trajectories``) to the image file ``path`` (format from
    its suffix: .png, .svg, .pdf ...); returns the path written."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    x0, y0, x1, y1 = world_map.bounds
    aspect = max((y1 - y0), 1e-9) / max((x1 - x0), 1e-9)
    fig = Figure(figsize=(width, max(2.5, min(3 * width, width * aspect + 0.8))), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    draw_world(ax, world_map, trajectories=trajectories,
               title=world_map.name if title is None else title)
    fig.tight_layout()
    out = os.fspath(path)
    try:
        fig.savefig(out)
    except (OSError, ValueError) as exc:
        raise ArbiterInputError(f"{out}: cannot write the image: {exc}") from None
    return out


def figure(w: float, h: float, dpi: int = 110) -> Any:
    """A matplotlib Figure of ``w`` x ``h`` inches at ``dpi``, drawn off-screen (Agg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def colors_for(labels: Sequence[str]) -> dict[str, Any]:
    """One colour per label: tab10, or tab20 for more than ten labels."""
    from matplotlib import colormaps
    cmap = colormaps["tab10" if len(labels) <= 10 else "tab20"]
    return {lab: cmap(i % cmap.N) for i, lab in enumerate(labels)}


def safe_name(name: str) -> str:
    """``name`` with every character but letters, digits and ``-_.`` replaced by ``_`` (for file names)."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)
