"""Cyclone DDS with ROS 2's conventions: ``rt/`` topics, ROS QoS, one participant.

What makes a plain DDS participant a peer of ROS 2 nodes is only naming and QoS
(the types are in :mod:`.msgs`): rmw_cyclonedds publishes ``/cmd_vel`` as the DDS
topic ``rt/cmd_vel``. A :class:`Session` owns the participant and every reader and
writer it made, so closing it releases them together.

Imports cyclonedds at module level: import this module only where DDS is used.
"""

from __future__ import annotations

import threading
import time
from typing import Any
from xml.sax.saxutils import escape

from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from tauframe.errors import UserError
from tauframe.ros.settings import DdsSettings, QosSettings

#: domain id -> (xml, Domain): Cyclone configures a domain once per process, so a
#: second session on the same id (the tests' robot and simulator) shares it
_DOMAINS: dict[int, tuple[str | None, Domain]] = {}
_LOCK = threading.Lock()


def dds_topic(ros_name: str) -> str:
    """The DDS topic rmw_cyclonedds uses for a ROS 2 topic."""
    return "rt/" + ros_name.lstrip("/")


def _attr(value: str) -> str:
    return escape(value, {'"': "&quot;"})


def domain_xml(settings: DdsSettings) -> str | None:
    """Cyclone XML for the transport settings; None leaves Cyclone's defaults."""
    if settings.config is not None:
        return settings.config
    general = ""
    if settings.interface is not None:
        general += (
            f'<Interfaces><NetworkInterface name="{escape(settings.interface)}"/></Interfaces>'
        )
    if settings.multicast is not None:
        general += f"<AllowMulticast>{str(settings.multicast).lower()}</AllowMulticast>"
    discovery = ""
    if settings.peers:
        peers = "".join(
            f'<Peer address="{escape(p, {chr(34): "&quot;"})}"/>' for p in settings.peers
        )
        discovery = (
            "<ParticipantIndex>auto</ParticipantIndex>"
            f"<MaxAutoParticipantIndex>{settings.max_participants}</MaxAutoParticipantIndex>"
            f"<Peers>{peers}</Peers>"
        )
    if not general and not discovery:
        return None
    return (
        '<CycloneDDS><Domain id="any">'
        f"<General>{general}</General><Discovery>{discovery}</Discovery>"
        "</Domain></CycloneDDS>"
    )


def qos(settings: QosSettings, type_hash: str | None = None) -> Qos:
    """ROS 2's mapping of a QoS profile (volatile durability, keep-last history), with
    the type hash in USER_DATA as rmw_cyclonedds (Iron and later) writes it."""
    reliability = (
        Policy.Reliability.Reliable(max_blocking_time=100_000_000)
        if settings.reliability == "reliable"
        else Policy.Reliability.BestEffort
    )
    policies: list[Any] = [
        reliability,
        Policy.History.KeepLast(settings.depth),
        Policy.Durability.Volatile,
    ]
    if type_hash is not None:
        policies.append(Policy.Userdata(f"typehash={type_hash};".encode()))
    return Qos(*policies)


def _hash(msg_type: type) -> str | None:
    from tauframe.ros.msgs import TYPE_HASHES, TYPES

    name = next((n for n, c in TYPES.items() if c is msg_type), None)
    return TYPE_HASHES.get(name) if name is not None else None


def _domain(domain_id: int, xml: str | None) -> Domain:
    with _LOCK:
        known = _DOMAINS.get(domain_id)
        if known is not None:
            if known[0] != xml:
                raise UserError(
                    f"DDS domain {domain_id} is already configured differently in this process"
                )
            return known[1]
        try:
            domain = Domain(domain_id, xml)
        except Exception as exc:
            raise UserError(
                f"DDS domain {domain_id}: Cyclone rejected the transport config ({exc})"
            ) from None
        _DOMAINS[domain_id] = (xml, domain)
        return domain


class Reader:
    """A data reader with its own wait set, so a caller can block with a timeout."""

    def __init__(self, participant: DomainParticipant, topic: Topic[Any], qos_: Qos) -> None:
        self.reader = DataReader(participant, topic, qos_)
        self._condition = ReadCondition(
            self.reader, SampleState.NotRead | ViewState.Any | InstanceState.Any
        )
        self._waitset = WaitSet(participant)
        self._waitset.attach(self._condition)

    def take(self, n: int = 256) -> list[Any]:
        """Every sample queued now (oldest first), without waiting."""
        samples: list[Any] = self.reader.take(N=n)
        return [s for s in samples if not isinstance(s, InvalidSample)]

    def wait(self, timeout_s: float) -> bool:
        """Block until a sample is queued or the timeout passes; True if one is."""
        return bool(self._waitset.wait(max(0, int(timeout_s * 1e9))))

    def matched(self) -> int:
        return len(self.reader.get_matched_publications())


class Session:
    """One DomainParticipant on a ROS 2 domain and the endpoints made from it."""

    def __init__(self, domain_id: int, settings: DdsSettings) -> None:
        self.domain_id = domain_id
        self._domain = _domain(domain_id, domain_xml(settings))
        self.participant = DomainParticipant(domain_id)
        self._topics: dict[str, Topic[Any]] = {}
        self._endpoints: list[Any] = []

    def _topic(self, ros_name: str, msg_type: type) -> Topic[Any]:
        key = dds_topic(ros_name)
        topic = self._topics.get(key)
        if topic is None:
            topic = Topic(self.participant, key, msg_type)
            self._topics[key] = topic
        return topic

    def writer(self, ros_name: str, msg_type: type, settings: QosSettings) -> DataWriter[Any]:
        topic = self._topic(ros_name, msg_type)
        writer = DataWriter(self.participant, topic, qos(settings, _hash(msg_type)))
        self._endpoints.append(writer)
        return writer

    def reader(self, ros_name: str, msg_type: type, settings: QosSettings) -> Reader:
        topic = self._topic(ros_name, msg_type)
        reader = Reader(self.participant, topic, qos(settings, _hash(msg_type)))
        self._endpoints.append(reader)
        return reader

    def close(self) -> None:
        """Drop every entity; CPython deletes them (and the participant) right here."""
        self._endpoints.clear()
        self._topics.clear()
        self.__dict__.pop("participant", None)


def flush(writer: DataWriter[Any], timeout_s: float) -> bool:
    """Wait until reliable readers acknowledged what was written (e.g. the final stop).

    cyclonedds 11.0.1's wait_for_acks raises AttributeError instead of returning
    False on a timeout; both mean "not acknowledged in time".
    """
    try:
        return bool(writer.wait_for_acks(int(timeout_s * 1e9)))
    except AttributeError:
        return False


def wait_matched(check: Any, timeout_s: float, poll_s: float = 0.01) -> bool:
    """Poll ``check()`` (a matched-endpoint count) until it is non-zero or time runs out."""
    deadline = time.monotonic() + timeout_s
    while True:
        if check():
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(poll_s)
