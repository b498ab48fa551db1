"""A small raster view of a world, the robot and its trail, for ``render_mode="rgb_array"``.

Drawn with Pillow from the world's :class:`~arbiter_core.protocols.WorldMap` (any
Simulation offers one), so it needs nothing from the simulator plugin.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from PIL import Image, ImageDraw

from arbiter_core.protocols import WorldMap

BACKGROUND = (255, 255, 255)
WALL = (0, 0, 0)
OBSTACLE = (150, 150, 150)
MARKER = (0, 200, 220)
DOOR_LINE = (0, 120, 140)
CROSSED = (200, 200, 200)
TRAIL = (220, 60, 60)
ROBOT = (30, 80, 200)


class Renderer:
    """Draws frames of one world at a fixed scale (``max_size`` pixels along its longer side)."""

    def __init__(self, world_map: WorldMap, max_size: int = 480, margin: int = 8):
        self.map = world_map
        xmin, ymin, xmax, ymax = world_map.bounds
        span = max(xmax - xmin, ymax - ymin, 1e-9)
        self.scale = (max_size - 2 * margin) / span
        self.margin = margin
        self.width = int(math.ceil((xmax - xmin) * self.scale)) + 2 * margin
        self.height = int(math.ceil((ymax - ymin) * self.scale)) + 2 * margin
        self._xmin, self._ymax = xmin, ymax

    def _px(self, x: float, y: float) -> tuple[float, float]:
        return (self.margin + (x - self._xmin) * self.scale,
                self.margin + (self._ymax - y) * self.scale)      # image rows grow downwards

    def frame(self, pose: tuple[float, float, float], trail: Sequence[tuple[float, float]] = (),
              doors_crossed: int = 0) -> np.ndarray:
        """An H x W x 3 uint8 image of the world with the robot at ``pose``."""
        img = Image.new("RGB", (self.width, self.height), BACKGROUND)
        draw = ImageDraw.Draw(img)
        m = self.map
        for poly in m.obstacles:
            pts = [self._px(float(x), float(y)) for x, y in np.asarray(poly)]
            if len(pts) >= 3:
                draw.polygon(pts, fill=OBSTACLE)
        for k, door in enumerate(m.doors):
            crossed = k < doors_crossed
            pts = [self._px(float(x), float(y)) for x, y in np.asarray(door.marker)]
            if len(pts) >= 3:
                draw.polygon(pts, fill=CROSSED if crossed else MARKER)
            (x0, y0), (x1, y1) = np.asarray(door.line)
            draw.line([self._px(x0, y0), self._px(x1, y1)], fill=CROSSED if crossed else DOOR_LINE, width=1)
        for (x0, y0), (x1, y1) in np.asarray(m.walls).reshape(-1, 2, 2):
            draw.line([self._px(x0, y0), self._px(x1, y1)], fill=WALL, width=2)
        if len(trail) >= 2:
            draw.line([self._px(x, y) for x, y in trail], fill=TRAIL, width=1)
        x, y, th = pose
        r = max(2.0, m.robot_radius * self.scale)
        cx, cy = self._px(x, y)
        draw.ellipse([cx - r, cy - r, cx + r, cy + r], outline=ROBOT, width=2)
        draw.line([(cx, cy), (cx + r * math.cos(th), cy - r * math.sin(th))], fill=ROBOT, width=2)
        return np.asarray(img, dtype=np.uint8).copy()
