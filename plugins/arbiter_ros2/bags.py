"""Reading recorded bags and writing MCAP files of ROS 2 messages.

:func:`read_bag` reads an ``.mcap`` file (through ``mcap``, its messages decoded by ``rosbags``)
or a rosbag2 directory, MCAP or SQLite storage (through ``rosbags``).
:class:`McapOut` writes an MCAP file of ROS 2 (CDR) messages with their Humble message
definitions, to a temporary file renamed into place at the end: a failure leaves no
half-written output.
"""
from __future__ import annotations

import contextlib
import os
import sqlite3
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arbiter_core.errors import ArbiterInputError
from . import require


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: its topic, ROS 2 type, log time (ns) and decoded value
    (an object with the message's fields as attributes)."""

    topic: str
    type: str
    t_ns: int
    msg: Any


@dataclass(frozen=True)
class Bag:
    """A bag's topics (name -> type) and its messages on the topics asked for, by time."""

    path: Path
    topics: dict[str, str]
    messages: list[BagMessage]
    count: int = 0                 # messages in the whole bag, on every topic


def _read_mcap_file(path: Path, wanted: Collection[str] | None) -> Bag:
    """An MCAP file's messages, the CDR of each decoded by rosbags' typestore (ROS 2 Humble's
    types, plus any the file's schemas define)."""
    reader_mod = require("mcap.reader")
    typesys = require("rosbags.typesys")
    try:
        with open(path, "rb") as fh:
            reader = reader_mod.make_reader(fh, validate_crcs=True)
            summary = reader.get_summary()
            schemas = summary.schemas if summary else {}
            topics = {c.topic: schemas[c.schema_id].name if c.schema_id in schemas else ""
                      for c in (summary.channels.values() if summary else [])}
            chosen = None if wanted is None else [t for t in wanted if t in topics]
            store = typestore(typesys, schemas.values())
            msgs = [BagMessage(ch.topic, sc.name, int(m.log_time), store.deserialize_cdr(m.data, sc.name))
                    for sc, ch, m in reader.iter_messages(topics=chosen, log_time_order=True)] if chosen != [] else []
            count = summary.statistics.message_count if summary and summary.statistics else len(msgs)
    except ArbiterInputError:
        raise
    except Exception as exc:  # noqa: BLE001 - any reader failure is bad input
        raise ArbiterInputError(f"{path}: cannot read it as an MCAP file of ROS 2 messages: "
                                f"{type(exc).__name__}: {exc}") from None
    return Bag(path, topics, msgs, count)


def typestore(typesys: Any, schemas: Any) -> Any:
    """ROS 2 Humble's typestore with the message definitions of ``schemas`` it lacks added."""
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    extra: dict = {}
    for sc in schemas:
        if sc.name not in store.types and sc.encoding == "ros2msg":
            extra.update(typesys.get_types_from_msg(sc.data.decode(), sc.name))
    if extra:
        store.register(extra)
    return store


def check_rosbag2_dir(path: Path) -> None:
    """One line for a directory that is no rosbag2 bag (it has no ``metadata.yaml``),
    naming what it holds and what to do."""
    if (path / "metadata.yaml").is_file():
        return
    mcaps, dbs = sorted(path.glob("*.mcap")), sorted(path.glob("*.db3"))
    if mcaps:
        raise ArbiterInputError(f"{path}: a rosbag2 directory needs its metadata.yaml, and this one has none; it "
                                f"holds {mcaps[0].name}: give that file instead ({mcaps[0]})")
    if dbs:
        raise ArbiterInputError(f"{path}: a rosbag2 directory needs its metadata.yaml, and this one has none; it "
                                f"holds {dbs[0].name} (SQLite storage): 'ros2 bag reindex {path}' writes one")
    raise ArbiterInputError(f"{path}: not a rosbag2 directory (no metadata.yaml) and no .mcap file in it; "
                            "expected an .mcap file or a rosbag2 directory")


def check_sqlite_storage(path: Path) -> None:
    """One line for a rosbag2 directory whose SQLite storage (``*.db3``) fails SQLite's own
    ``PRAGMA integrity_check`` (its pages, b-trees and indexes). SQLite keeps no checksum of
    the data, so a byte changed inside a message's serialized data is not found here: it
    reads as recorded (docs/ros2.md)."""
    for db in sorted(path.glob("*.db3")):
        try:
            with contextlib.closing(sqlite3.connect(f"{db.resolve().as_uri()}?mode=ro", uri=True)) as con:
                found = [str(row[0]) for row in con.execute("PRAGMA integrity_check(1)")]
        except sqlite3.Error as exc:
            found = [str(exc)]
        if found != ["ok"]:
            what = " ".join(" ".join(found).replace("*** in database main ***", "").split())
            raise ArbiterInputError(f"{path}: {db.name}: the SQLite storage is damaged ({what}); expected a "
                                    "database that passes SQLite's integrity check")


def _read_rosbag2_dir(path: Path, wanted: Collection[str] | None) -> Bag:
    check_rosbag2_dir(path)
    check_sqlite_storage(path)
    highlevel = require("rosbags.highlevel")
    try:
        with highlevel.AnyReader([path]) as reader:
            topics = {c.topic: c.msgtype for c in reader.connections}
            conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
            msgs = [BagMessage(c.topic, c.msgtype, int(t), reader.deserialize(raw, c.msgtype))
                    for c, t, raw in reader.messages(connections=conns)] if conns else []
            count = int(reader.message_count)
    except Exception as exc:  # noqa: BLE001 - any reader failure is bad input
        raise ArbiterInputError(f"{path}: cannot read it as a rosbag2 directory: {type(exc).__name__}: {exc}") from None
    msgs.sort(key=lambda m: m.t_ns)
    return Bag(path, topics, msgs, count)


def read_bag(path: str | os.PathLike, topics: Collection[str] | None = None) -> Bag:
    """The bag at ``path`` (an ``.mcap`` file or a rosbag2 directory), its messages on
    ``topics`` only (default: all) in log-time order."""
    p = Path(path)
    if p.is_dir():
        return _read_rosbag2_dir(p, topics)
    if not p.is_file():
        raise ArbiterInputError(f"{p}: bag not found (expected an .mcap file or a rosbag2 directory)")
    return _read_mcap_file(p, topics)


def check_output(path: str | os.PathLike) -> Path:
    """``path`` as an MCAP file to write, refused in one line if it cannot be one: a
    directory, or a file in a directory that does not exist."""
    p = Path(path)
    if p.is_dir():
        raise ArbiterInputError(f"{p}: is a directory; expected the path of the .mcap file to write")
    if not p.parent.is_dir():
        raise ArbiterInputError(f"{p}: the output's directory does not exist")
    return p


class McapOut:
    """An MCAP file of ROS 2 messages, written to ``path`` atomically on a clean exit::

        with McapOut("run.mcap") as out:
            out.write("/cmd_vel", "geometry_msgs/msg/Twist", t_ns, messages.twist(0.2, 0.0))
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self._tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        self._schemas: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    def __enter__(self) -> "McapOut":
        writer_mod = require("mcap_ros2.writer")
        typesys = require("rosbags.typesys")
        self._store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
        check_output(self.path)
        self._fh = open(self._tmp, "wb")
        self._writer = writer_mod.Writer(self._fh)
        return self

    def write(self, topic: str, msgtype: str, t_ns: int, message: dict) -> None:
        """Write one message (a dict of the type's fields) at log time ``t_ns``."""
        schema = self._schemas.get(msgtype)
        if schema is None:
            text, _ = self._store.generate_msgdef(msgtype, ros_version=2)
            schema = self._schemas[msgtype] = self._writer.register_msgdef(msgtype, text)
        self._writer.write_message(topic, schema, message, log_time=int(t_ns), publish_time=int(t_ns),
                                   sequence=self.counts.get(topic, 0))
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def __exit__(self, exc_type: Any, *exc: Any) -> None:
        try:
            if exc_type is None:
                self._writer.finish()
            self._fh.close()
            if exc_type is None:
                os.replace(self._tmp, self.path)
        finally:
            if self._tmp.exists():
                self._tmp.unlink()
