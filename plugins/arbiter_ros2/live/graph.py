"""A participant on a ROS 2 graph through cyclonedds, on ROS 2's wire conventions.

- The ROS 2 topic ``/name`` is the DDS topic ``rt/name``; types carry ROS 2's DDS names
  (:mod:`.dds_types`).
- The domain is ``ROS_DOMAIN_ID`` (0 when unset). ``CYCLONEDDS_URI`` configures Cyclone DDS
  as it configures a ROS 2 node on ``rmw_cyclonedds_cpp``; without it, ``ROS_LOCALHOST_ONLY=1``
  (Humble) or ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (Jazzy) keeps every packet on the
  loopback interface (multicast discovery on ``lo``); otherwise Cyclone's defaults apply.
- QoS: the profiles below are ROS 2's own (rmw's sensor-data and default profiles, rclcpp's
  clock QoS, tf2's static broadcaster), all in plain CDR (XCDR1), as ROS 2 writes.
"""
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication
from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from arbiter_core.errors import ArbiterInputError

from . import dds_types

#: The highest domain id whose RTPS ports fit in 16 bits.
MAX_DOMAIN_ID = 232
#: Cyclone DDS on the loopback interface only, with multicast discovery there.
LOOPBACK_CONFIG = ('<CycloneDDS><Domain id="any"><General><Interfaces>'
                   '<NetworkInterface name="lo" multicast="true"/></Interfaces></General></Domain></CycloneDDS>')


@dataclass(frozen=True)
class Profile:
    """A QoS profile: reliability, the depth of a keep-last history, durability."""

    name: str
    reliable: bool
    depth: int
    transient_local: bool = False

    def qos(self) -> Qos:
        reliability = (Policy.Reliability.Reliable(duration(milliseconds=100)) if self.reliable
                       else Policy.Reliability.BestEffort)
        durability = Policy.Durability.TransientLocal if self.transient_local else Policy.Durability.Volatile
        return Qos(reliability, durability, Policy.History.KeepLast(self.depth),
                   Policy.DataRepresentation(use_cdrv0_representation=True))


#: ``rmw_qos_profile_sensor_data``: what sensors publish, and what a subscriber that takes
#: any publisher (best effort matches reliable writers too) reads with.
SENSOR_DATA = Profile("sensor data", reliable=False, depth=5)
#: ``rmw_qos_profile_default``: commands, odometry, ``/tf``, ``/arbiter/state``.
DEFAULT = Profile("default", reliable=True, depth=10)
#: ``rclcpp::ClockQoS``.
CLOCK = Profile("clock", reliable=False, depth=1)
#: tf2's ``StaticBroadcasterQoS``: late joiners get the last message.
STATIC = Profile("static", reliable=True, depth=1, transient_local=True)


def dds_topic(name: str) -> str:
    """The DDS topic of the ROS 2 topic ``name``."""
    return "rt" + (name if name.startswith("/") else "/" + name)


def domain_id(environ: Mapping[str, str] = os.environ) -> int:
    """``ROS_DOMAIN_ID`` (0 when unset or empty), checked."""
    text = environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return 0
    if not text.isdigit() or int(text) > MAX_DOMAIN_ID:
        raise ArbiterInputError(f"ROS_DOMAIN_ID: expected an integer 0..{MAX_DOMAIN_ID}, got {text!r}")
    return int(text)


def dds_config(environ: Mapping[str, str] = os.environ) -> str | None:
    """The Cyclone DDS configuration to apply, or None where ``CYCLONEDDS_URI`` (or nothing) decides."""
    if environ.get("CYCLONEDDS_URI", "").strip():
        return None
    localhost = (environ.get("ROS_LOCALHOST_ONLY", "").strip() == "1"
                 or environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").strip().upper() == "LOCALHOST")
    return LOOPBACK_CONFIG if localhost else None


class Subscription:
    """One topic's reader; :meth:`take` returns what arrived since, decoded."""

    def __init__(self, graph: "Graph", name: str, ros_type: str, profile: Profile):
        self.name, self.ros_type, self.distro = name, ros_type, graph.distro
        self._reader = DataReader(graph.participant, graph.topic(name, ros_type, profile), qos=profile.qos())
        self.condition = ReadCondition(self._reader, SampleState.NotRead | ViewState.Any | InstanceState.Any)

    def take(self) -> list[Any]:
        """The new messages, oldest first."""
        try:
            samples = self._reader.take(N=256)
        except Exception as exc:  # noqa: BLE001 - an undecodable sample is bad input
            raise ArbiterInputError(f"{self.name}: a message could not be decoded as {self.ros_type} in "
                                    f"{self.distro}'s layout (another distribution's? --distro): "
                                    f"{type(exc).__name__}: {exc}") from None
        return [s for s in samples if s.sample_info.valid_data]


class Publisher:
    """One topic's writer; :meth:`publish` takes a message dict or struct."""

    def __init__(self, graph: "Graph", name: str, ros_type: str, profile: Profile):
        self.name, self.cls = name, dds_types.struct_type(ros_type, graph.distro)
        self._writer = DataWriter(graph.participant, graph.topic(name, ros_type, profile), qos=profile.qos())

    def publish(self, message: Any) -> None:
        self._writer.write(message if isinstance(message, self.cls) else dds_types.to_struct(self.cls, message))

    @property
    def matched(self) -> int:
        """How many readers this writer is matched with."""
        return len(self._writer.get_matched_subscriptions())

    def flush(self, seconds: float) -> bool:
        """Wait up to ``seconds`` until every reliable reader has what was written; False if
        some had not by then."""
        try:
            return bool(self._writer.wait_for_acks(duration(seconds=seconds)))
        except AttributeError:   # cyclonedds 11.0.1 raises this on a timeout instead of returning False
            return False


class Graph:
    """A participant on the ROS 2 graph: typed topics, publishers, subscriptions, one wait."""

    def __init__(self, *, distro: str = "humble", environ: Mapping[str, str] = os.environ):
        if distro not in dds_types.DISTROS:
            raise ArbiterInputError(f"--distro: expected one of {', '.join(dds_types.DISTROS)}, got {distro!r}")
        self.distro, self.domain = distro, domain_id(environ)
        config = dds_config(environ)
        self._domain = Domain(self.domain, config) if config else None
        self.participant = DomainParticipant(self.domain)
        self._topics: dict[str, Topic] = {}
        self._waitset = WaitSet(self.participant)
        self._publications = BuiltinDataReader(self.participant, BuiltinTopicDcpsPublication)

    def topic(self, name: str, ros_type: str, profile: Profile) -> Topic:
        key = dds_topic(name)
        if key not in self._topics:
            self._topics[key] = Topic(self.participant, key, dds_types.struct_type(ros_type, self.distro),
                                      qos=profile.qos())
        return self._topics[key]

    def publisher(self, name: str, ros_type: str, profile: Profile) -> Publisher:
        return Publisher(self, name, ros_type, profile)

    def subscription(self, name: str, ros_type: str, profile: Profile) -> Subscription:
        sub = Subscription(self, name, ros_type, profile)
        self._waitset.attach(sub.condition)
        return sub

    def wait(self, seconds: float) -> None:
        """Until a subscription has new data, or ``seconds`` pass."""
        self._waitset.wait(duration(seconds=max(0.0, seconds)))

    def publications(self) -> dict[str, set[str]]:
        """ROS 2 topic -> the ROS 2 types other participants publish it as (what discovery saw)."""
        out: dict[str, set[str]] = {}
        mine = self.participant.guid
        for s in self._publications.read(N=4096):
            name = getattr(s, "topic_name", None) or ""
            if name.startswith("rt/") and getattr(s, "type_name", None) and s.participant_key != mine:
                out.setdefault(name[2:], set()).add(dds_types.ros_name(s.type_name))
        return out

    def close(self) -> None:
        """Leave the graph (peers see this participant go at once, not after its lease)."""
        self._waitset = self._publications = None
        self._topics.clear()
        self.participant = self._domain = None
