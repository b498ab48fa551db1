"""Loading a bag's inputs for a robot (:mod:`.inputs` says what and how): absent sensors, the
laser's mount, every series, and the windows of bag time to drive."""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from arbiter_core.errors import ArbiterInputError

from .bags import Bag
from .frames import BASE_FRAME, FrameTree, Mount
from .inputs import (MAX_GAP, ROLES, TF_TYPE, BagInputs, RobotInputs, Series, frame_of, marker_series,
                     odometry_series, topic_messages)
from .scans import ScanReader, range_value
from .windows import drive_windows


def sonar_topics(robot: RobotInputs, topics: Mapping[str, str | None]) -> list[str]:
    n = len(robot.sonar[1].positions) if robot.sonar else 0
    prefix = topics.get("sonar") or ROLES["sonar"][0]
    return [topics.get(f"sonar{k}") or f"{prefix}/{k}" for k in range(n)]


def absent_sensors(bag: Bag, robot: RobotInputs, topics: Mapping[str, str | None]) -> tuple[list[str], list[str]]:
    """(the sensors left out, one note per sensor saying so): a role given as ``none``, or an
    optional sensor whose default topic is not in the bag."""
    absent, notes = [], []
    for role, what in (("scan", "its laser"), ("odom", "its odometry")):
        if role in topics and topics[role] is None:
            raise ArbiterInputError(f"--topics {role}=none: robot {robot.robot!r} cannot run without {what}")
    for role, entry in (("markers", robot.camera), ("sonar", robot.sonar)):
        if entry is None:
            continue
        name = entry[0]
        first = sonar_topics(robot, topics)[0] if role == "sonar" else topics.get(role) or ROLES[role][0]
        if role in topics and topics[role] is None:
            why = f"--topics {role}=none"
        elif role not in topics and first not in bag.topics and name in robot.optional:
            why = f"no {first} in the bag"
        else:
            continue
        if name not in robot.optional:
            can = ", ".join(robot.optional) or "none"
            raise ArbiterInputError(f"--topics {role}=none: robot {robot.robot!r} cannot run without its sensor "
                                    f"{name!r} (it can run without: {can})")
        absent.append(name)
        never = ", ".join(robot.optional[name]) or "no antigen"
        notes.append(f"robot {robot.robot!r} runs without sensor {name!r} ({why}): {never} never presents")
    return absent, notes


def laser_mount(bag: Bag, msgs: list, tree: FrameTree, *, laser_pose: Any, laser_frame: str | None,
                base_frame: str) -> Mount:
    if laser_pose is not None:
        x, y, yaw = laser_pose
        return Mount.planar(x, y, math.radians(yaw))
    frame = laser_frame or frame_of(msgs)
    return tree.require(frame, base_frame, f"{bag.path}: the scan")


def scan_series(bag: Bag, topic: str, robot: RobotInputs, mount: Mount, resample: bool,
                notes: list[str]) -> Series:
    msgs = topic_messages(bag, "scan", topic, ROLES["scan"][1], "scan")
    reader = ScanReader(robot.laser_model(), mount, resample)
    times, values = [], []
    for m in msgs:
        r = reader.read(m.msg, f"{bag.path}: {topic} at t={m.t_ns / 1e9:.3f} s")
        if r is not None:
            times.append(m.t_ns)
            values.append(r)
    c = reader.codes
    if c.no_return or c.too_close or c.invalid:
        notes.append(f"{topic}: {c.no_return} beams without a return (+inf, read as the laser's range), "
                     f"{c.too_close} nearer than range_min (-inf, read as range_min), {c.invalid} without a "
                     f"measurement (nan, or outside range_min..range_max) filled from their nearest beams"
                     + (f"; {c.invalid_scans} scans without any measurement left out" if c.invalid_scans else ""))
    if not times:
        raise ArbiterInputError(f"{bag.path}: topic {topic!r} (scan): no scan has a measurement")
    return Series(times, values)


def sonar_series(bag: Bag, robot: RobotInputs, topics: Mapping[str, str | None]) -> list[Series]:
    sonar = robot.sonar[1]
    out = []
    for k, topic in enumerate(sonar_topics(robot, topics)):
        msgs = topic_messages(bag, f"sonar {k}", topic, ROLES["sonar"][1], f"sonar{k}")
        pairs = [(m.t_ns, range_value(m.msg, sonar.min_range, sonar.max_range)) for m in msgs]
        pairs = [(t, v) for t, v in pairs if v is not None]
        if not pairs:
            raise ArbiterInputError(f"{bag.path}: topic {topic!r} (sonar {k}): no reading has a measurement")
        out.append(Series([t for t, _ in pairs], [v for _, v in pairs]))
    return out


def load_inputs(bag: Bag, robot: RobotInputs, topics: Mapping[str, str | None], *, resample: bool = True,
                start: float | None = None, end: float | None = None, max_gap: float = MAX_GAP,
                skip_gaps: bool = False, laser_pose: Any = None, laser_frame: str | None = None,
                base_frame: str = BASE_FRAME, warn: Any = None) -> BagInputs:
    """Check and index the bag's inputs for ``robot`` (:mod:`.inputs`)."""
    if not bag.count:
        raise ArbiterInputError(f"{bag.path}: the bag is empty (no messages)")
    tree = FrameTree.of(m.msg for m in bag.messages if m.type == TF_TYPE)
    absent, notes = absent_sensors(bag, robot, topics)
    scan_topic, odom_topic = topics.get("scan") or ROLES["scan"][0], topics.get("odom") or ROLES["odom"][0]
    scan_msgs = topic_messages(bag, "scan", scan_topic, ROLES["scan"][1], "scan")
    mount = laser_mount(bag, scan_msgs, tree, laser_pose=laser_pose, laser_frame=laser_frame, base_frame=base_frame)
    scan = scan_series(bag, scan_topic, robot, mount, resample, notes)
    odom = odometry_series(topic_messages(bag, "odom", odom_topic, ROLES["odom"][1], "odom"), f"{bag.path}: ")
    required = {scan_topic: scan, odom_topic: odom}
    markers = sonar = None
    if robot.camera is not None and robot.camera[0] not in absent:
        topic = topics.get("markers") or ROLES["markers"][0]
        msgs = topic_messages(bag, "markers", topic, ROLES["markers"][1], "markers")
        mounts: dict[str, Mount | None] = {}

        def mount_of(frame: str) -> Mount | None:
            if frame not in mounts:
                mounts[frame] = None if frame == base_frame else tree.require(frame, base_frame,
                                                                              f"{bag.path}: {topic}")
            return mounts[frame]
        markers = marker_series(msgs, mount_of, f"{bag.path}: {topic}")
    if robot.sonar is not None and robot.sonar[0] not in absent:
        sonar = sonar_series(bag, robot, topics)
        required.update({t: s for t, s in zip(sonar_topics(robot, topics), sonar)})
    t0 = min(s.times[0] for s in [*required.values(), *([markers] if markers else [])])
    windows = drive_windows(bag.path, required, t0, start, end, max_gap, skip_gaps, warn)
    return BagInputs(scan, odom, markers, sonar, windows, t0, tuple(absent), notes, int(round(max_gap * 1e9)))
