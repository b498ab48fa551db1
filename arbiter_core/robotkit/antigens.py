"""The eight antigens of Table 1 and their detector, over any robot's readings.

A robot plugin registers a subclass of :class:`Table1Detector` with its ``name`` and its
default thresholds and sensor names (class attribute ``DEFAULTS``).
"""
from __future__ import annotations

from typing import Any

from ..errors import ArbiterInputError
from ..interfaces import AntigenDetector, Readings
from ..network import Presentation
from ..validation import check_number, require_reading


ANTIGENS = ("object left", "object centre", "object right", "Z_av >= threshold",
            "Z_av < threshold", "stalled", "blocked behind", "door marker seen")
PRIORITIES = (2, 2, 2, 0, 3, 4, 5, 1)
OBJECT_LEFT, OBJECT_CENTRE, OBJECT_RIGHT, OPEN, CLOSE, STALLED, BLOCKED_BEHIND, MARKER = range(8)


def sector_group(sector: int, n_sectors: int = 6, left_first: bool = True) -> int:
    """Antigen 0, 1 or 2 (object left / centre / right) for R_min = ``sector`` (1..6)."""
    third = n_sectors // 3
    g = 0 if sector <= third else (1 if sector <= 2 * third else 2)
    return g if left_first else 2 - g


class Table1Detector(AntigenDetector):
    """Table 1's antigens from a laser, a rear range reading, the odometry and a camera.

    0-2 object left / centre / right: Z_min < ``object_distance`` (0.55 m) with R_min in
    sectors 1-2 / 3-4 / 5-6 (1-2 the robot's left). 3: Z_av >= ``zav_threshold``
    (0.45 m); 4: Z_av < it. 5 stalled: the robot travelled less than
    ``stall_distance`` (0.01 m) since the previous iteration's reading; never in the
    first iteration of an episode (there is no previous one). 6 blocked behind:
    stalled and E_av < ``blocked_distance`` (0.35 m). 7: a marker is in the camera's view.

    ``laser``, ``sonar``, ``odometry``, ``camera``: the names of the sensors to read
    (``sonar`` is any reading with E_av, the mean range behind the robot; a robot without
    a camera or a rear reading passes ``None``, and a missing reading of either (an
    ``absent`` sensor) is as if it were ``None``: antigen 7 or 6 then never presents).
    The defaults of every parameter but ``priorities`` and ``first_iteration_stalled``
    are the class's ``DEFAULTS``. ``priorities``: the ranking of antigens 0-7 (Table 1: 2, 2, 2, 0, 3, 4, 5,
    1; the dominant antigen is the presenting one of highest priority, the lower index
    on ties). ``first_iteration_stalled``: whether antigen 5 may present in the first
    iteration (False). ``left_first``: must match the laser's sector numbering.
    ``detect`` must be called once per iteration, in order (it keeps the previous
    iteration's odometer total).
    """

    antigens = ANTIGENS
    priorities = PRIORITIES
    stall_antigens = frozenset({STALLED, BLOCKED_BEHIND})
    #: The defaults of the thresholds (m) and of the sensor names (a robot's subclass sets them).
    DEFAULTS: dict = {"object_distance": 0.55, "zav_threshold": 0.45, "stall_distance": 0.01,
                      "blocked_distance": 0.35, "left_first": True, "laser": "laser", "sonar": "sonar",
                      "odometry": "odometry", "camera": "camera"}
    _UNSET: Any = object()

    def __init__(self, object_distance: float | None = None, zav_threshold: float | None = None,
                 stall_distance: float | None = None, blocked_distance: float | None = None,
                 first_iteration_stalled: bool = False, left_first: bool | None = None,
                 laser: str | None = None, sonar: Any = _UNSET, odometry: str | None = None,
                 camera: Any = _UNSET, priorities: Any = PRIORITIES):
        d = self.DEFAULTS
        object_distance = d["object_distance"] if object_distance is None else object_distance
        zav_threshold = d["zav_threshold"] if zav_threshold is None else zav_threshold
        stall_distance = d["stall_distance"] if stall_distance is None else stall_distance
        blocked_distance = d["blocked_distance"] if blocked_distance is None else blocked_distance
        left_first = d["left_first"] if left_first is None else left_first
        laser, odometry = d["laser"] if laser is None else laser, d["odometry"] if odometry is None else odometry
        sonar = d["sonar"] if sonar is self._UNSET else sonar
        camera = d["camera"] if camera is self._UNSET else camera
        try:
            pr = tuple(int(p) for p in priorities)
        except (TypeError, ValueError):
            raise ArbiterInputError(f"priorities: expected 8 integers, got {priorities!r}") from None
        if len(pr) != len(ANTIGENS):
            raise ArbiterInputError(f"priorities: expected 8 integers, got {len(pr)}")
        self.priorities = pr
        self.object_distance = check_number("object_distance", object_distance, low=0.0)
        self.zav_threshold = check_number("zav_threshold", zav_threshold, low=0.0)
        self.stall_distance = check_number("stall_distance", stall_distance, low=0.0)
        self.blocked_distance = check_number("blocked_distance", blocked_distance, low=0.0)
        self.first_iteration_stalled = bool(first_iteration_stalled)
        self.left_first = bool(left_first)
        self.laser, self.sonar, self.odometry, self.camera = laser, sonar, odometry, camera
        # R_min sector (index 1..6) -> antigen 0/1/2
        self._group = (None,) + tuple(sector_group(s, 6, self.left_first) for s in range(1, 7))
        self._prev: float | None = None
        self.last_moved: float | None = None

    def reset(self) -> None:
        self._prev = None
        self.last_moved = None

    def _get(self, readings: Readings, name: str) -> Any:
        return require_reading(readings, name, f"detector {self.name!r}")

    def detect(self, readings: Readings) -> Presentation:
        scan = self._get(readings, self.laser)
        zmin = scan.z_min
        pres = []
        if zmin < self.object_distance:
            pres.append(self._group[scan.r_min])
        pres.append(OPEN if scan.z_av >= self.zav_threshold else CLOSE)
        total = self._get(readings, self.odometry).total
        prev, self._prev = self._prev, total
        if prev is None:
            self.last_moved = None
            stalled = self.first_iteration_stalled
        else:
            self.last_moved = moved = total - prev
            stalled = moved < self.stall_distance
        if stalled:
            pres.append(STALLED)
            rear = None if self.sonar is None else readings.get(self.sonar)
            if rear is not None and rear.e_av < self.blocked_distance:
                pres.append(BLOCKED_BEHIND)
        view = None if self.camera is None else readings.get(self.camera)
        if view is not None and view.blobs:
            pres.append(MARKER)
        # dominant: highest priority, lower index on ties (as Presentation.by_priority)
        pr = self.priorities
        dom = pres[0]
        for j in pres:
            if pr[j] > pr[dom]:
                dom = j
        return Presentation(pres, dom)
