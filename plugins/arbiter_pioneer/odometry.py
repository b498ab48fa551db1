"""The Pioneer's odometry: the world's total path length."""
from __future__ import annotations

from arbiter_core.robotkit.odometry import Odometry
from arbiter_core.robotkit.odometry import OdometrySensor as OdometryModel

__all__ = ["Odometry", "OdometrySensor"]


class OdometrySensor(OdometryModel):
    """Odometry: the world's total path length (m); the reading is the running total."""

    name = "odometry"
