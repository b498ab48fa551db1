"""The input fuzzer's bag family (tests/test_fuzz_inputs.py drives it): mutations of ROS 2
bags handed to ``arbiter drive BAG --robot R -o out.mcap``.

Two recorded logs are the seeds: a TurtleBot3-style drive (tests/tb3_bag.py: laser, odometry,
/tf_static) and the Pioneer's scripted run in M1 (tests/ros2_robot.py: laser, eight sonar
topics, markers). An input is one of them changed in what it records (a topic dropped, a
topic given another message type, an empty bag, a message's number, array or frame changed,
its times moved) and written as a rosbag2 directory (SQLite or MCAP storage) or an MCAP file;
or a written bag changed as a file (truncated, garbage bytes, its metadata.yaml gone or cut,
its data file gone); with the command's options changed beside it (odd ``--topics`` strings,
windows, gaps, poses, frames, parameters, robots, outputs). The contract is the other
families': exit 0 with a readable MCAP file at ``-o``, or exit 2 with one line and no output
file, nothing half-written beside it, the input bag untouched.
"""
from __future__ import annotations

import copy
import math
import os
import random
import shutil
from pathlib import Path
from typing import Any

import numpy as np

#: The seed logs' length (s of bag time): a handful of iterations per drive.
SECONDS = 3.0
ROBOTS = {"tb3": "turtlebot3", "pioneer": "pioneer3dx"}
#: Values that replace a float field, an array, a frame name.
FLOATS = (math.nan, math.inf, -math.inf, 0.0, -1.0, -0.0, 1e30, -1e30, 1e-300, 3.5, 2 * math.pi)
STRINGS = ("", "/", "nowhere", "base_link", "base_scan", "odom", "laser", "é✓", "a" * 300, " ")
#: --topics strings a user might type (right, wrong and odd).
TOPICS = ("scan=/scan", "odom=/odom", "scan=/odom", "odom=/scan", "scan=", "=/scan", "scan", "/scan",
          "scan=none", "odom=none", "markers=none", "sonar=none", "sonar=/sonar", "sonar=/nothing",
          "sonar0=/sonar/1", "sonar99=/x", "sonarX=/x", "laser=/scan", "SCAN=/scan", "scan=/scan=/x",
          "scan=/tf_static", "markers=/scan", "scan=scan", "scan=/scan,odom=/odom", "scan=/a odom=/b",
          "scan=//", "scan=/ scan", "é=/é", "", " ", ",", "=", "scan=None", "scan=NONE", "odom=/odom odom=none")
OPTIONS = (("--start", ("0", "1", "-1", "0.5", "nan", "inf", "-inf", "1e9", "x", "", "2.9")),
           ("--end", ("0", "1", "-1", "2", "nan", "inf", "1e9", "x", "0.1", "3")),
           ("--max-gap", ("0", "-1", "0.01", "1", "nan", "inf", "x", "1e-12", "1e12")),
           ("--laser-pose", ("0,0,0", "0.1,0,180", "nan,0,0", "0,0", "1,2,3,4", "x,y,z", "inf,0,0", "")),
           ("--laser-frame", ("base_scan", "laser", "nowhere", "", "base_link", "/base_scan")),
           ("--base-frame", ("base_link", "base_footprint", "nowhere", "", "odom")),
           ("--params", ("{b: 80}", "{k2: 1.5}", "{}", "[", "x", "{b: nan}", "{nobody: 1}", "null", "{b: -1}",
                         "{D1:1}", "1")),
           ("--paratope", ("D1", "D2", "D3", "D9", "none.csv", "", "x")),
           ("--arbiter", ("R8", "R1", "idiotypic", "table", "memory", "nobody", "")),
           ("--seed", ("0", "-1", "1e3", "x", str(2 ** 70))))
FLAGS = ("--skip-gaps", "--noise", "--no-resample")


def to_plain(value: Any) -> Any:
    """A message dict with numpy arrays as lists (so that a mutation can walk it)."""
    if isinstance(value, dict):
        return {k: to_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def seed_logs() -> dict[str, list]:
    """(t_ns, topic, type, message) of each seed robot's recording."""
    from ros2_robot import ScriptedRobot
    from tb3_bag import tb3_log

    from arbiter_core.episode import Episode
    from arbiter_core.experiments import load_builtin_paratope

    robot = ScriptedRobot(time_limit=SECONDS)
    Episode(robot, "R8", load_builtin_paratope("D1"), 3, robot=ROBOTS["pioneer"],
            components={"laser": {"noise": 0.0}}).run()
    logs = {"tb3": tb3_log(SECONDS), "pioneer": robot.log}
    return {k: [(t, topic, ty, to_plain(msg)) for t, topic, ty, msg in log] for k, log in logs.items()}


def leaves(value: Any, path: tuple = ()) -> list[tuple[tuple, Any]]:
    """(path, value) of every float, list and string in a message dict."""
    out = []
    if isinstance(value, dict):
        for k, v in value.items():
            out += leaves(v, path + (k,))
    elif isinstance(value, list):
        out.append((path, value))
        if value and isinstance(value[0], dict):
            for i, v in enumerate(value):
                out += leaves(v, path + (i,))
    elif isinstance(value, float) or isinstance(value, str):
        out.append((path, value))
    return out


def put(msg: dict, path: tuple, value: Any) -> None:
    for k in path[:-1]:
        msg = msg[k]
    msg[path[-1]] = value


def odd_leaf(old: Any, rng: random.Random) -> Any:
    if isinstance(old, str):
        return rng.choice(STRINGS)
    if isinstance(old, float):
        return rng.choice(FLOATS)
    if old and isinstance(old[0], dict):                      # a list of transforms or markers
        return rng.choice(([], old[:1], old + old))
    n = len(old)
    return rng.choice(([], [rng.choice(FLOATS)], [math.nan] * n, [math.inf] * n, [0.0] * n, old + old,
                       old[: n // 2], [rng.choice(FLOATS)] * n, [-1.0] * n))


def mutate_message(log: list, rng: random.Random) -> str:
    """A field of one message, or of every message of its topic, set to an odd value."""
    if not log:
        return "no message to change"
    k = rng.randrange(len(log))
    topic, every = log[k][1], rng.random() < 0.5
    spots = [p for p, _ in leaves(log[k][3]) if p]
    if not spots:
        return f"nothing to change in {topic}"
    path = rng.choice(spots)
    new = None
    for i, (t, tp, ty, msg) in enumerate(log):
        if i == k or every and tp == topic:
            try:
                old = msg
                for p in path:
                    old = old[p]
            except (KeyError, IndexError, TypeError):
                continue
            new = odd_leaf(old, rng) if new is None or not every else new
            put(msg, path, copy.deepcopy(new))
    return f"{'every' if every else 'one'} {topic} {'.'.join(map(str, path))} -> {short(new)}"


def short(value: Any) -> str:
    text = repr(value)
    return text if len(text) < 60 else text[:57] + "..."


def mutate_topics(log: list, rng: random.Random) -> tuple[list, str]:
    """A topic dropped, or given another topic's message type (and messages), or the bag emptied."""
    if not log:
        return log, "no topic to change"
    topics = sorted({e[1] for e in log})
    op = rng.choice(("drop", "drop", "retype", "retype", "empty", "first"))
    if op == "drop":
        gone = rng.choice(topics)
        return [e for e in log if e[1] != gone], f"drop {gone}"
    if op == "retype":
        topic = rng.choice(topics)
        others = [e for e in log if e[1] != topic]
        if not others:
            return log, "nothing to retype"
        _, src, ty, msg = rng.choice(others)
        return [(t, tp, ty, copy.deepcopy(msg)) if tp == topic else (t, tp, tyy, m_)
                for t, tp, tyy, m_ in log], f"{topic} carries {ty} (from {src})"
    if op == "empty":
        return [], "no messages"
    n = rng.choice((1, 2, 5))
    return log[:n], f"first {n} messages only"


def mutate_times(log: list, rng: random.Random) -> tuple[list, str]:
    """One topic's times moved: shifted far, reversed, all at one instant, a gap, or scaled."""
    if not log:
        return log, "no time to move"
    topic = rng.choice(sorted({e[1] for e in log}))
    times = [e[0] for e in log if e[1] == topic]
    op = rng.choice(("shift", "reverse", "same", "gap", "scale", "huge"))
    if op == "shift":
        d = rng.choice((10 ** 9, -(10 ** 9), 10 ** 12, 2 * 10 ** 9))
        new = [max(t + d, 0) for t in times]
    elif op == "reverse":
        new = times[::-1]
    elif op == "same":
        new = [times[0]] * len(times)
    elif op == "gap":
        mid = times[len(times) // 2]
        new = [t + (int(1.5e9) if t >= mid else 0) for t in times]
    elif op == "scale":
        new = [t * rng.choice((10, 100)) for t in times]
    else:
        new = [t + 2 ** 62 for t in times]
    it = iter(new)
    out = [(next(it), tp, ty, msg) if tp == topic else (t, tp, ty, msg) for t, tp, ty, msg in log]
    return sorted(out, key=lambda e: e[0]), f"{topic} times: {op}"


def write_log(path: Path, log: list, form: str) -> Path:
    """``log`` as a rosbag2 directory (``sqlite3``/``mcap`` storage) or an MCAP file (``file``)."""
    from ros2_robot import write_rosbag2

    if form == "file":
        folder = path.with_name(path.name + ".d")
        write_rosbag2(folder, log, storage="mcap")
        data = next(folder.glob("*.mcap"))
        target = path.with_suffix(".mcap")
        data.rename(target)
        shutil.rmtree(folder)
        return target
    write_rosbag2(path, log, storage=form)
    return path


def data_file(bag: Path) -> Path | None:
    if bag.is_file():
        return bag
    found = sorted(bag.glob("*.mcap")) + sorted(bag.glob("*.db3"))
    return found[0] if found else None


def mutate_file(bag: Path, rng: random.Random) -> str:
    """A written bag changed as bytes: its data file truncated, overwritten in part, replaced
    with garbage or emptied, or gone; its metadata.yaml gone, cut or changed."""
    data = data_file(bag)
    meta = bag / "metadata.yaml" if bag.is_dir() else None
    ops = ["truncate", "truncate", "garbage", "spray", "zero"]
    if meta is not None:
        ops += ["no-metadata", "no-metadata", "cut-metadata", "edit-metadata", "no-data", "extra"]
    op = rng.choice(ops)
    if op in ("truncate", "garbage", "spray", "zero") and data is not None:
        raw = data.read_bytes()
        if op == "truncate":
            n = rng.choice((0, 1, 8, rng.randrange(len(raw)), len(raw) - rng.randrange(1, 64)))
            data.write_bytes(raw[:max(n, 0)])
            return f"{data.name} truncated at {n} of {len(raw)} bytes"
        if op == "garbage":
            data.write_bytes(rng.randbytes(rng.choice((1, 100, 5000))))
            return f"{data.name} replaced by garbage"
        if op == "spray":
            buf = bytearray(raw)
            for _ in range(rng.choice((1, 4, 32))):
                i = rng.randrange(len(buf))
                buf[i] = rng.randrange(256)
            data.write_bytes(bytes(buf))
            return f"{data.name}: random bytes changed"
        data.write_bytes(b"")
        return f"{data.name} emptied"
    if op == "no-metadata":
        meta.unlink()
        return "metadata.yaml removed"
    if op == "cut-metadata":
        text = meta.read_text(encoding="utf-8")
        n = rng.randrange(len(text))
        meta.write_text(text[:n], encoding="utf-8")
        return f"metadata.yaml cut at {n}"
    if op == "edit-metadata":
        from fuzzing import mutate_text
        text, what = mutate_text(meta.read_text(encoding="utf-8"), rng)
        meta.write_bytes(text.encode("utf-8", "surrogateescape"))
        return f"metadata.yaml: {what}"
    if op == "no-data" and data is not None:
        data.unlink()
        return f"{data.name} removed"
    (bag / "notes.txt").write_text("not a bag\n", encoding="utf-8")
    return "an extra file beside the bag"


def odd_options(rng: random.Random) -> tuple[list[str], str]:
    """Zero to three options changed, and odd --topics items."""
    argv: list[str] = []
    if rng.random() < 0.3:
        items = [rng.choice(TOPICS) for _ in range(rng.randint(1, 3))]
        argv += ["--topics", *items]
    for _ in range(rng.choice((0, 0, 0, 1, 1, 2))):
        if rng.random() < 0.2:
            argv.append(rng.choice(FLAGS))
        else:
            name, values = rng.choice(OPTIONS)
            argv += [f"{name}={rng.choice(values)}"]
    return argv, " ".join(argv) or "default options"


def bag_input(logs: dict[str, list], folder: Path, rng: random.Random) -> tuple[Path | None, str, str]:
    """A mutated bag written under ``folder``: (its path, the robot it was recorded for, what was
    done); no path if the change is one the message type cannot carry."""
    source = rng.choice(sorted(logs))
    log, done = copy.deepcopy(logs[source]), []
    for _ in range(rng.choice((0, 1, 1, 2))):
        r = rng.random()
        if r < 0.4:
            done.append(mutate_message(log, rng))
        elif r < 0.7:
            log, what = mutate_topics(log, rng)
            done.append(what)
        else:
            log, what = mutate_times(log, rng)
            done.append(what)
    form = rng.choice(("sqlite3", "mcap", "file"))
    try:
        bag = write_log(folder / "bag", log, form)
    except Exception:  # noqa: BLE001 - a change the message type cannot carry (a fixed array's length)
        return None, "", "unwritable"
    if rng.random() < 0.45:
        done.append(mutate_file(bag, rng))
    return bag, ROBOTS[source], f"{source} as {form}: {'; '.join(done) or 'as recorded'}"


def odd_path(folder: Path, rng: random.Random) -> tuple[Path, str]:
    """A bag path that is not a bag: missing, an empty directory, an empty or garbage file."""
    op = rng.choice(("missing", "empty-dir", "empty-file", "garbage-file", "text"))
    p = folder / ("bag.mcap" if op != "empty-dir" else "bag")
    if op == "empty-dir":
        p.mkdir()
    elif op == "empty-file":
        p.write_bytes(b"")
    elif op == "garbage-file":
        p.write_bytes(rng.randbytes(300))
    elif op == "text":
        p.write_text("topics: [/scan]\n", encoding="utf-8")
    return p, op


def snapshot(path: Path) -> dict[str, bytes]:
    if path.is_file():
        return {path.name: path.read_bytes()}
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()} \
        if path.is_dir() else {}


def mcap_problem(path: Path) -> str | None:
    """Why ``path`` is no complete MCAP file of the drive's decisions (None: it is one)."""
    from mcap.reader import make_reader
    try:
        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
    except Exception as exc:  # noqa: BLE001 - unreadable output is the finding
        return f"half-written: exit 0 and {path.name} is no MCAP file ({type(exc).__name__}: {exc})"
    topics = {c.topic for c in summary.channels.values()} if summary else set()
    if "/cmd_vel" not in topics:
        return f"half-written: exit 0 and {path.name} has no /cmd_vel ({sorted(topics)})"
    return None


def drive_case(logs: dict[str, list], folder: Path, rng: random.Random, fam: Any) -> None:
    """One input: a mutated bag (or a path that is none) driven with odd options, judged and
    tallied by ``fam`` (tests/test_fuzz_inputs.py's Family)."""
    folder.mkdir()
    if rng.random() < 0.1:
        bag, what = odd_path(folder, rng)
        robot = rng.choice(sorted(ROBOTS.values()))
    else:
        bag, robot, what = bag_input(logs, folder, rng)
        if bag is None:
            fam.tally.skipped["bag: a change the message type cannot carry"] += 1
            shutil.rmtree(folder)
            return
    if rng.random() < 0.05:
        robot = rng.choice(("nobody", "", "laser", "TurtleBot3"))
    out_dir = folder / "out"
    out_dir.mkdir()
    out = out_dir / "out.mcap"
    r = rng.random()
    if r < 0.04:
        out = folder / "no-such-dir" / "out.mcap"
    elif r < 0.07:
        out = out_dir                                         # an existing directory
    options, said = odd_options(rng)
    before = snapshot(bag)
    argv = ["drive", str(bag), "--robot", robot, "-o", str(out), *options]

    def expect(o: Any) -> str | None:
        if snapshot(bag) != before:
            return "the input bag changed"
        if o.code == 0:
            return mcap_problem(out) if out.is_file() else f"half-written: exit 0 and no {out.name}"
        if o.code == 2 and out.is_file():
            return f"half-written: a refused drive left {out.name}"
        return None

    fam.check(argv, f"{what}; {said}", {}, writes=out_dir, expect=expect)
    shutil.rmtree(folder)
