"""Where a sensor's frame sits on the robot: the transforms of ``/tf_static`` and ``/tf``.

:class:`FrameTree` holds ``geometry_msgs/msg/TransformStamped`` edges (parent = the
header's ``frame_id``, child = ``child_frame_id``) and answers :meth:`FrameTree.mount`:
a frame's pose in the robot's base frame (``base_link``) as a :class:`Mount`, composed in 3-D
along the tree, so that a laser mounted upside down (its z axis down) scans clockwise in
``base_link`` as it does on the robot. A mount is fixed: a transform that ``/tf`` repeats is
taken at its first message.
"""
from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError

#: The robot's frame the sensor models' mounts are given in.
BASE_FRAME = "base_link"


@dataclass(frozen=True)
class Mount:
    """A sensor frame in the base frame: its origin ``(x, y)`` (m), and the rotation that
    takes a direction in the sensor frame to the base frame (3 x 3)."""

    x: float
    y: float
    rotation: tuple[tuple[float, float, float], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))

    @classmethod
    def planar(cls, x: float, y: float, yaw: float) -> "Mount":
        """A mount at ``(x, y)`` turned by ``yaw`` (rad) about z."""
        c, s = math.cos(yaw), math.sin(yaw)
        return cls(float(x), float(y), ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)))

    @property
    def origin(self) -> tuple[float, float]:
        return (self.x, self.y)

    def bearings(self, angles: np.ndarray) -> np.ndarray:
        """The base-frame bearings (rad, in [-pi, pi)) of the sensor-frame directions at
        ``angles`` (rad, counter-clockwise about the sensor's z): each direction
        ``cos a x + sin a y`` rotated into the base frame and projected on its floor."""
        a = np.asarray(angles, dtype=float)
        r = np.asarray(self.rotation, dtype=float)
        dx = r[0, 0] * np.cos(a) + r[0, 1] * np.sin(a)
        dy = r[1, 0] * np.cos(a) + r[1, 1] * np.sin(a)
        return (np.arctan2(dy, dx) + math.pi) % (2 * math.pi) - math.pi

    def describe(self) -> str:
        yaw = math.degrees(math.atan2(self.rotation[1][0], self.rotation[0][0]))
        flip = ", upside down" if self.rotation[2][2] < 0 else ""
        return f"({self.x:.3f}, {self.y:.3f}) m, yaw {yaw:.1f} deg{flip}"


def _matrix(q: Any) -> np.ndarray:
    x, y, z, w = (float(getattr(q, k)) for k in "xyzw")
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


class FrameTree:
    """The transforms of a bag's ``/tf_static`` and ``/tf`` (module docstring)."""

    def __init__(self) -> None:
        self._parent: dict[str, tuple[str, np.ndarray, np.ndarray]] = {}

    def add_message(self, msg: Any) -> None:
        """Add every transform of a ``tf2_msgs/msg/TFMessage`` not known yet."""
        for tf in msg.transforms:
            child, parent = str(tf.child_frame_id).lstrip("/"), str(tf.header.frame_id).lstrip("/")
            if child in self._parent or not child or not parent:
                continue
            t = tf.transform.translation
            self._parent[child] = (parent, _matrix(tf.transform.rotation),
                                   np.array([float(t.x), float(t.y), float(t.z)]))

    @classmethod
    def of(cls, messages: Iterable[Any]) -> "FrameTree":
        tree = cls()
        for msg in messages:
            tree.add_message(msg)
        return tree

    @property
    def frames(self) -> list[str]:
        return sorted(set(self._parent) | {p for p, _, _ in self._parent.values()})

    def _to_root(self, frame: str) -> tuple[str, np.ndarray, np.ndarray]:
        """(root, R, t): the frame's pose in the root of its tree."""
        r, t, seen = np.eye(3), np.zeros(3), {frame}
        while frame in self._parent:
            parent, rp, tp = self._parent[frame]
            r, t = rp @ r, rp @ t + tp
            frame = parent
            if frame in seen:
                break
            seen.add(frame)
        return frame, r, t

    def mount(self, frame: str, base: str = BASE_FRAME) -> Mount | None:
        """The pose of ``frame`` in ``base``, or None if the tree does not join them."""
        frame, base = frame.lstrip("/"), base.lstrip("/")
        if frame == base:
            return Mount(0.0, 0.0)
        root_f, rf, tf = self._to_root(frame)
        root_b, rb, tb = self._to_root(base)
        if root_f != root_b:
            return None
        r, t = rb.T @ rf, rb.T @ (tf - tb)
        return Mount(float(t[0]), float(t[1]), tuple(tuple(float(v) for v in row) for row in r))

    def require(self, frame: str, base: str, what: str) -> Mount:
        """:meth:`mount`, or one line naming the frame, the frames known and the overrides."""
        m = self.mount(frame, base)
        if m is not None and not all(math.isfinite(v) for v in (m.x, m.y, *m.rotation[0], *m.rotation[1])):
            raise ArbiterInputError(f"{what}: the transform of frame {frame!r} to {base!r} in /tf_static or /tf is "
                                    f"not finite (x, y = {m.x}, {m.y} m); give --laser-pose X,Y,YAW_DEG (its pose "
                                    f"in {base})")
        if m is None:
            known = ", ".join(self.frames) or "none (the bag has no /tf_static or /tf)"
            raise ArbiterInputError(f"{what}: frame {frame!r} has no transform to {base!r} in /tf_static or /tf "
                                    f"(frames known: {known}); give --laser-pose X,Y,YAW_DEG (its pose in {base}) "
                                    f"or --laser-frame FRAME")
        return m
