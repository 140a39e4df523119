"""The ROS 2 wire over Cyclone DDS: loopback-only configuration, participants, ROS 2 QoS and
topic names, and :class:`DdsTransport`, the ROS 2 back end of the node runner.

ROS 2 (``rmw_cyclonedds_cpp``) publishes a topic ``/<name>`` as the DDS topic ``rt/<name>`` with
the IDL type ``<pkg>::msg::dds_::<Type>_`` (see :mod:`roscert.ros._dds_types`) in plain
little-endian CDR. Speaking exactly that, a real ROS 2 node on the same domain (``ROS_DOMAIN_ID``)
and the same loopback configuration sees roscert's topics and roscert sees its topics; no
``rclpy`` is needed.

Loopback only: Cyclone DDS multicasts discovery on every interface unless told otherwise. Every
participant roscert creates is configured from ``CYCLONEDDS_URI``, and :func:`require_loopback_config`
refuses (``InputError`` naming ``CYCLONEDDS_URI``) unless that configuration binds to 127.0.0.1,
disables multicast and discovers peers by unicast on 127.0.0.1. :func:`loopback_config` builds such
a configuration; :func:`ensure_loopback_env` installs it when the variable is unset.
"""

from __future__ import annotations

import ipaddress
import itertools
import logging
import os
import threading
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable, Mapping, MutableMapping
from typing import Any

from roscert._io import read_input_text
from roscert.errors import InputError, SpecError
from roscert.ros._dds_types import from_idl, idl_type, ros_type_name, to_idl
from roscert.ros._runner import ReceiveInfo, RosData, TopicBinding

_log = logging.getLogger("roscert.ros.dds")

CONFIG_ENV = "CYCLONEDDS_URI"
"""The environment variable Cyclone DDS (and every ROS 2 node on rmw_cyclonedds) reads its
configuration from."""

DOMAIN_ENV = "ROS_DOMAIN_ID"
"""The environment variable ROS 2 takes the DDS domain from."""

MAX_DOMAIN_ID = 232
"""Largest DDS domain id whose RTPS ports (7400 + 250·id + …) still fit in 16 bits."""

DEFAULT_MAX_PARTICIPANTS = 32
"""``MaxAutoParticipantIndex`` of :func:`loopback_config`: how many participants (each node,
each test process) one domain may hold on this machine. Unicast discovery probes every index,
so it is a bound, not a reservation."""

_ALLOWED = ("an inline <CycloneDDS> XML or file:// URI whose Domain has General/Interfaces/"
            "NetworkInterface address=\"127.0.0.1\" multicast=\"false\", General/AllowMulticast "
            "false, Discovery/Peers/Peer address=\"127.0.0.1\" and Discovery/ParticipantIndex auto")


def loopback_config(max_participants: int = DEFAULT_MAX_PARTICIPANTS) -> str:
    """A Cyclone DDS configuration (inline XML, usable as ``CYCLONEDDS_URI``) that keeps all
    traffic on 127.0.0.1: one loopback interface without multicast, multicast disallowed,
    unicast discovery of peers on 127.0.0.1 with automatic participant indices
    ``0 … max_participants``."""
    if isinstance(max_participants, bool) or not isinstance(max_participants, int) \
            or not 1 <= max_participants <= 120:
        raise InputError(f"max_participants must be an integer in 1..120, got {max_participants!r}",
                         field="max_participants", allowed="integer 1..120")
    return (
        '<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">'
        "<General><Interfaces>"
        '<NetworkInterface address="127.0.0.1" multicast="false"/>'
        "</Interfaces><AllowMulticast>false</AllowMulticast></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>{max_participants}</MaxAutoParticipantIndex>"
        '<Peers><Peer address="127.0.0.1"/></Peers></Discovery>'
        "</Domain></CycloneDDS>"
    )


def _refuse(reason: str) -> InputError:
    return InputError(f"refusing to start Cyclone DDS: {reason}", field=CONFIG_ENV, allowed=_ALLOWED)


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _children(elem: ET.Element, name: str) -> list[ET.Element]:
    return [c for c in elem if _local(c.tag) == name]


def _is_loopback(address: str) -> bool:
    host = address.strip()
    if host.startswith("[") and "]" in host:  # [::1]:port
        host = host[1:host.index("]")]
    elif host.count(":") == 1:  # a.b.c.d:port
        host = host.split(":", 1)[0]
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_loopback_config(xml_text: str) -> None:
    """Raise ``InputError`` (field ``CYCLONEDDS_URI``) unless ``xml_text`` is a Cyclone DDS
    configuration that keeps every domain on loopback: each ``Domain`` names only loopback
    network interfaces with ``multicast="false"``, sets ``AllowMulticast`` to false, lists
    only loopback discovery peers (at least one) and uses ``ParticipantIndex`` ``auto`` (or a
    fixed index), without which unicast discovery finds no one."""
    try:
        root = ET.fromstring(xml_text)
    except ET.ParseError as exc:
        raise _refuse(f"the configuration is not well-formed XML ({exc})") from None
    if _local(root.tag) != "CycloneDDS":
        raise _refuse(f"the root element is <{_local(root.tag)}>, not <CycloneDDS>")
    domains = _children(root, "Domain")
    if not domains:
        raise _refuse("the configuration has no <Domain> section")
    for dom in domains:
        label = f"Domain Id={dom.get('Id', 'any')!r}"
        general = _children(dom, "General")
        discovery = _children(dom, "Discovery")
        if len(general) != 1 or len(discovery) != 1:
            raise _refuse(f"{label} needs exactly one General and one Discovery section")
        gen, disc = general[0], discovery[0]
        for legacy in _children(gen, "NetworkInterfaceAddress"):
            if not _is_loopback(legacy.text or ""):
                raise _refuse(f"{label}: NetworkInterfaceAddress {legacy.text!r} is not loopback")
        ifaces = [n for i in _children(gen, "Interfaces") for n in _children(i, "NetworkInterface")]
        if not ifaces:
            raise _refuse(f"{label}: General/Interfaces names no NetworkInterface")
        for nic in ifaces:
            addr, name = nic.get("address"), nic.get("name")
            if not ((addr is not None and _is_loopback(addr)) or (addr is None and name == "lo")):
                raise _refuse(f"{label}: NetworkInterface {addr or name!r} is not loopback")
            if nic.get("multicast", "").strip().lower() != "false":
                raise _refuse(f"{label}: NetworkInterface {addr or name!r} lacks multicast=\"false\"")
            if nic.get("autodetermine", "false").strip().lower() != "false":
                raise _refuse(f"{label}: NetworkInterface autodetermine must be false")
        allow = _children(gen, "AllowMulticast")
        if len(allow) != 1 or (allow[0].text or "").strip().lower() != "false":
            raise _refuse(f"{label}: General/AllowMulticast must be false")
        peers = [p for ps in _children(disc, "Peers") for p in _children(ps, "Peer")]
        if not peers:
            raise _refuse(f"{label}: Discovery/Peers lists no Peer (unicast discovery needs one)")
        for peer in peers:
            paddr = peer.get("address") or peer.get("Address") or ""
            if not _is_loopback(paddr):
                raise _refuse(f"{label}: discovery Peer {paddr!r} is not loopback")
        index = _children(disc, "ParticipantIndex")
        text = (index[0].text or "").strip().lower() if len(index) == 1 else ""
        if not (text == "auto" or text.isdigit()):
            raise _refuse(f"{label}: Discovery/ParticipantIndex must be auto (got {text or 'none'!r})")


def require_loopback_config(env: Mapping[str, str] | None = None) -> str:
    """The loopback configuration in ``CYCLONEDDS_URI`` as XML text, checked by
    :func:`check_loopback_config`; ``InputError`` when the variable is unset, is not a single
    inline XML or ``file://`` document, or is not loopback-only. Every participant roscert
    creates goes through here."""
    env = os.environ if env is None else env
    uri = env.get(CONFIG_ENV, "").strip()
    if not uri:
        raise _refuse(f"{CONFIG_ENV} is not set (Cyclone DDS would multicast on every interface)")
    if uri.startswith("<"):
        text = uri
    else:
        path = uri[len("file://"):] if uri.startswith("file://") else uri
        if "," in path or "<" in path:
            raise _refuse(f"{CONFIG_ENV} must hold one configuration, got {uri!r}")
        try:
            text = read_input_text(path, field=CONFIG_ENV, allowed=_ALLOWED)
        except InputError as exc:
            raise _refuse(str(exc)) from None
    check_loopback_config(text)
    return text


def ensure_loopback_env(env: MutableMapping[str, str] | None = None,
                        max_participants: int = DEFAULT_MAX_PARTICIPANTS) -> str:
    """Install :func:`loopback_config` in ``CYCLONEDDS_URI`` when it is unset (child processes
    then inherit it); when it is set, check it instead of overriding it. Returns the XML."""
    env = os.environ if env is None else env
    if not env.get(CONFIG_ENV, "").strip():
        env[CONFIG_ENV] = loopback_config(max_participants)
    return require_loopback_config(env)


def domain_id_from_env(env: Mapping[str, str] | None = None) -> int:
    """The DDS domain id from ``ROS_DOMAIN_ID`` (ROS 2's variable), 0 when unset."""
    env = os.environ if env is None else env
    raw = env.get(DOMAIN_ENV, "").strip()
    if not raw:
        return 0
    if not raw.isdigit():
        raise InputError(f"{DOMAIN_ENV} must be an integer, got {raw!r}", field=DOMAIN_ENV,
                         allowed=f"integer 0..{MAX_DOMAIN_ID}")
    return check_domain_id(int(raw))


def check_domain_id(domain_id: Any) -> int:
    """Validate a DDS domain id (0 … 232)."""
    if isinstance(domain_id, bool) or not isinstance(domain_id, int) \
            or not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise InputError(f"domain_id must be an integer in 0..{MAX_DOMAIN_ID}, got {domain_id!r}",
                         field="domain_id", allowed=f"integer 0..{MAX_DOMAIN_ID}")
    return domain_id


# One Cyclone "domain" object per id and process: dds_create_domain fails when it exists.
_DOMAINS: dict[int, Any] = {}
_DOMAINS_CONFIG: dict[int, str] = {}
_DOMAINS_LOCK = threading.Lock()


def open_participant(domain_id: int | None = None) -> Any:
    """A ``cyclonedds.domain.DomainParticipant`` on ``domain_id`` (default ``ROS_DOMAIN_ID``),
    configured *explicitly* with the checked loopback configuration from ``CYCLONEDDS_URI``
    (so nothing else can widen it). Refuses with ``InputError`` when the configuration is
    missing or not loopback-only, or when the domain was already opened in this process with a
    different configuration."""
    from cyclonedds.domain import Domain, DomainParticipant

    did = domain_id_from_env() if domain_id is None else check_domain_id(domain_id)
    xml_text = require_loopback_config()
    with _DOMAINS_LOCK:
        if did not in _DOMAINS:
            _DOMAINS[did] = Domain(did, xml_text)
            _DOMAINS_CONFIG[did] = xml_text
        elif _DOMAINS_CONFIG[did] != xml_text:
            raise _refuse(f"domain {did} is already running in this process with another "
                          f"configuration")
        return DomainParticipant(did)


def dds_topic_name(ros_topic: str) -> str:
    """The DDS topic of a ROS 2 topic: ``/cmd_vel`` or ``cmd_vel`` → ``rt/cmd_vel`` (ROS 2's
    ``rt`` prefix for ordinary topics; names are absolute, without the leading slash)."""
    name = ros_topic.strip()
    if name.startswith("rt/"):
        name = name[3:]
    name = name.lstrip("/")
    if not name or "//" in name or name.endswith("/") or any(c.isspace() for c in name):
        raise InputError(f"not a valid ROS topic name: {ros_topic!r}", field="topic",
                         allowed="/name or name with segments [A-Za-z0-9_] separated by /")
    for seg in name.split("/"):
        if not all(c.isalnum() or c == "_" for c in seg) or seg[0].isdigit():
            raise InputError(f"not a valid ROS topic name: {ros_topic!r}", field="topic",
                             allowed="segments of [A-Za-z0-9_] not starting with a digit")
    return f"rt/{name}"


def ros2_qos(*, latched: bool = False, depth: int | None = 10, best_effort: bool = False) -> Any:
    """ROS 2's default QoS profile as a Cyclone ``Qos``: reliable (best-effort when
    ``best_effort``, ROS 2's sensor-data profile), keep-last ``depth`` (10; ``None`` for
    keep-all), volatile — or transient-local when ``latched`` (ROS 1's latched topics, e.g. the
    goal) — and XCDR1 (plain CDR) data representation, which is what rmw_cyclonedds speaks."""
    from cyclonedds.core import Policy, Qos
    from cyclonedds.util import duration

    if depth is not None and (isinstance(depth, bool) or not isinstance(depth, int) or depth < 1):
        raise InputError(f"depth must be an integer >= 1 or None, got {depth!r}", field="depth",
                         allowed="integer >= 1, or None for keep-all")
    return Qos(
        Policy.Reliability.BestEffort if best_effort
        else Policy.Reliability.Reliable(duration(milliseconds=100)),
        Policy.History.KeepAll if depth is None else Policy.History.KeepLast(depth),
        Policy.Durability.TransientLocal if latched else Policy.Durability.Volatile,
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


# ---------------------------------------------------------------------------------------------
# The transport


class _Subscription:
    __slots__ = ("binding", "callback", "reader", "condition", "counts", "senders")

    def __init__(self, binding: TopicBinding, callback: Callable[[RosData, ReceiveInfo], None],
                 reader: Any, condition: Any) -> None:
        self.binding = binding
        self.callback = callback
        self.reader = reader
        self.condition = condition
        self.counts: dict[int, int] = {}  # publication handle → arrivals so far
        self.senders: dict[int, str | None] = {}  # publication handle → sender identity


_IDENTITY_PREFIX = b"roscert.identity="
_instances = itertools.count()


class DdsTransport:
    """The ROS 2 wire as a :class:`~roscert.ros._runner.Transport` (ROSCoq's ``ROSMsgType``
    ``subscribe``/``publish`` for the DDS back end).

    One DDS participant on ``domain_id`` (default ``ROS_DOMAIN_ID``, else 0), created by
    :func:`open_participant` and therefore only with a checked loopback configuration. A binding
    ``/name`` of ROS type ``pkg/Type`` becomes the DDS topic ``rt/name`` of type
    ``pkg::msg::dds_::Type_``; payloads cross as :data:`~roscert.ros._runner.RosData` through
    :func:`~roscert.ros._dds_types.to_idl` / :func:`~roscert.ros._dds_types.from_idl`, so the topic
    table's conversions (``to_ros``/``from_ros``) are the same as for ROS 1.

    QoS: ROS 2's reliable profile, but keep-*all* history on roscert's own endpoints so that the
    link is loss-free and FIFO, which the runner's cause linking relies on (ROS 2 peers using the
    default keep-last 10 still match: history is not a requested/offered policy). Topics named in
    ``latched`` (e.g. the goal) are transient-local on both ends, ROS 1's latching; a ROS 2 peer
    must then ask for ``transient_local`` too. A reliable reader does not match a best-effort
    writer (ROS 2's sensor-data QoS, e.g. some ``/odom`` publishers): name such topics in
    ``best_effort`` to read them best-effort (messages may then be lost, and receives on them
    cannot be linked to their sends reliably). roscert's writers are always reliable, which
    best-effort readers accept.

    ``identity`` (``dds:<name>:<pid>:<n>``) is carried in each writer's ``user_data``, so a
    receiving roscert process reports it as :attr:`ReceiveInfo.sender`; writers of outside peers
    are reported by their DDS endpoint GUID. ``seq`` is the arrival count per remote writer.
    Deliveries run on one receive thread per transport (a DDS wait set), never on Cyclone's own
    threads.
    """

    def __init__(self, name: str = "roscert", *, domain_id: int | None = None,
                 latched: Iterable[str] = (), best_effort: Iterable[str] = ()) -> None:
        if not name or not all(c.isalnum() or c in "_-" for c in name):
            raise InputError(f"node name must be non-empty [A-Za-z0-9_-], got {name!r}",
                             field="name", allowed="[A-Za-z0-9_-]+")
        from cyclonedds.core import GuardCondition, WaitSet

        self.identity = f"dds:{name}:{os.getpid()}:{next(_instances)}"
        self.domain_id = domain_id_from_env() if domain_id is None else check_domain_id(domain_id)
        self._latched = frozenset(dds_topic_name(n) for n in latched)
        self._best_effort = frozenset(dds_topic_name(n) for n in best_effort)
        self._participant = open_participant(self.domain_id)
        self._lock = threading.RLock()
        self._topics: dict[str, tuple[Any, str]] = {}
        self._writers: dict[str, Any] = {}
        self._seq: dict[str, int] = {}
        self._pub_locks: dict[str, threading.Lock] = {}  # per DDS topic
        self._out: dict[str, tuple[Any, threading.Lock, str]] = {}  # ros_name → writer, lock, name
        self._subs: list[_Subscription] = []
        self._closed = False
        from cyclonedds.builtin import BuiltinDataReader, BuiltinTopicDcpsPublication

        self._publications = BuiltinDataReader(self._participant, BuiltinTopicDcpsPublication)
        self._waitset = WaitSet(self._participant)
        self._wake = GuardCondition(self._participant)
        self._waitset.attach(self._wake)
        self._thread: threading.Thread | None = None

    # -- Transport protocol -------------------------------------------------------------------

    def now_ns(self) -> int:
        """``CLOCK_MONOTONIC`` in nanoseconds (shared by all processes on this machine)."""
        return time.monotonic_ns()

    def advertise(self, binding: TopicBinding) -> None:
        """Create the DDS writer for ``binding`` (idempotent)."""
        self._writer(binding)

    def prepare(self, binding: TopicBinding, data: dict[str, Any]) -> Any:
        """The IDL sample for ``data`` (validated; built ahead of a delayed send, see
        :class:`~roscert.ros._runner.PreparingTransport`)."""
        return to_idl(binding.ros_type, data)

    def publish_prepared(self, binding: TopicBinding, prepared: Any) -> int:
        """Write a sample from :meth:`prepare`; returns its sequence number on this (identity,
        topic)."""
        out = self._out.get(binding.ros_name)
        if out is None:
            writer = self._writer(binding)
            name = dds_topic_name(binding.ros_name)
            with self._lock:
                out = self._out.setdefault(
                    binding.ros_name, (writer, self._pub_locks.setdefault(name, threading.Lock()),
                                       name))
        writer, lock, name = out
        # write and count under the topic's own lock (seq order = wire order), not the
        # transport's: the receive thread and other topics never delay a publish
        with lock:
            self._check_open()
            writer.write(prepared)
            seq = self._seq.get(name, 0)
            self._seq[name] = seq + 1
        return seq

    def publish(self, binding: TopicBinding, data: dict[str, Any]) -> int:
        """Write one sample; returns its sequence number on this (identity, topic)."""
        return self.publish_prepared(binding, self.prepare(binding, data))

    def subscribe(self, binding: TopicBinding,
                  callback: Callable[[RosData, ReceiveInfo], None]) -> None:
        """Create a DDS reader for ``binding`` and deliver each sample as
        ``callback(data, info)`` on this transport's receive thread."""
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState
        from cyclonedds.sub import DataReader

        with self._lock:
            self._check_open()
            topic, name = self._topic(binding)
            reader = DataReader(self._participant, topic, qos=self._qos(name, writer=False))
            cond = ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Any)
            self._subs.append(_Subscription(binding, callback, reader, cond))
            self._waitset.attach(cond)
            if self._thread is None:
                self._thread = threading.Thread(target=self._receive_loop, daemon=True,
                                                name=f"roscert-dds-{self.identity}")
                self._thread.start()
            else:
                self._wake.set(True)  # let the loop see the new reader

    def wait_for_subscribers(self, binding: TopicBinding, count: int, timeout: float) -> bool:
        """Block until ``count`` readers have matched our writer of ``binding``."""
        writer = self._writer(binding)
        deadline = time.monotonic() + timeout
        while True:
            if writer.get_publication_matched_status().current_count >= count:
                return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.002)

    def close(self) -> None:
        """Stop the receive thread and delete the participant with all its entities."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._wake.set(True)
            thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            thread.join(5.0)
        from cyclonedds.core import Entity

        ref = self._participant._ref
        Entity._entities.pop(ref, None)  # so the wrapper's __del__ does not delete it twice
        self._participant._delete(ref)  # dds_delete: children first, waits for the network side

    # -- extras (not in the protocol) ---------------------------------------------------------

    def wait_for_publishers(self, binding: TopicBinding, count: int, timeout: float) -> bool:
        """Block until every reader of ``binding`` has matched ``count`` writers."""
        deadline = time.monotonic() + timeout
        while True:
            with self._lock:
                subs = [s for s in self._subs if s.binding.ros_name == binding.ros_name]
            if subs and all(s.reader.get_subscription_matched_status().current_count >= count
                            for s in subs):
                return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.002)

    def __enter__(self) -> DdsTransport:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- internals ----------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise SpecError("DDS transport is closed", field="transport", allowed="an open transport")

    def _qos(self, name: str, *, writer: bool) -> Any:
        from cyclonedds.core import Policy, Qos

        if not writer:
            return ros2_qos(latched=name in self._latched, depth=None,
                            best_effort=name in self._best_effort)
        return Qos(*ros2_qos(latched=name in self._latched, depth=None),
                   Policy.Userdata(_IDENTITY_PREFIX + self.identity.encode()))

    def _topic(self, binding: TopicBinding) -> tuple[Any, str]:
        from cyclonedds.topic import Topic

        name = dds_topic_name(binding.ros_name)
        found = self._topics.get(name)
        if found is not None:
            if found[1] != ros_type_name(binding.ros_type):
                raise SpecError(f"topic {binding.ros_name!r} is already bound to {found[1]}",
                                field="ros_type", allowed=found[1])
            return found[0], name
        topic = Topic(self._participant, name, idl_type(binding.ros_type),
                      qos=self._qos(name, writer=False))
        self._topics[name] = (topic, ros_type_name(binding.ros_type))
        return topic, name

    def _writer(self, binding: TopicBinding) -> Any:
        from cyclonedds.pub import DataWriter

        with self._lock:
            self._check_open()
            topic, name = self._topic(binding)
            writer = self._writers.get(name)
            if writer is None:
                writer = DataWriter(self._participant, topic, qos=self._qos(name, writer=True))
                self._writers[name] = writer
            return writer

    def _sender(self, sub: _Subscription, handle: int) -> str | None:
        """The identity of the remote writer ``handle``, from the built-in DCPSPublication
        topic (which keeps a writer's description after it left, unlike the matched-publication
        query: a short-lived peer may be gone before its samples are taken)."""
        if handle in sub.senders:
            return sub.senders[handle]
        sender: str | None = None
        ep = next((e for e in self._publications.read(N=100_000)
                   if e.sample_info.instance_handle == handle), None)
        if ep is not None:
            sender = f"dds:{ep.key}"
            for policy in ep.qos:
                data = getattr(policy, "data", None)
                if type(policy).__name__ == "Userdata" and isinstance(data, bytes) \
                        and data.startswith(_IDENTITY_PREFIX):
                    sender = data[len(_IDENTITY_PREFIX):].decode("utf-8", "replace")
        sub.senders[handle] = sender
        return sender

    def _receive_loop(self) -> None:
        last = 0  # the previous delivery's arrival_ns
        while True:
            self._waitset.wait(200_000_000)  # 0.2 s: also a safety net for missed wakeups
            with self._lock:
                if self._closed:
                    return
                self._wake.set(False)
                subs = list(self._subs)
            for sub in subs:
                while True:
                    try:
                        samples = sub.reader.take(N=64, condition=sub.condition)
                    except Exception:  # noqa: BLE001 — only after close() deleted the reader
                        if self._closed:
                            return
                        raise
                    if not samples:
                        break
                    for s in samples:
                        info = s.sample_info
                        if not info.valid_data:
                            continue
                        handle = info.publication_handle
                        seq = sub.counts.get(handle, 0)
                        sub.counts[handle] = seq + 1
                        # read per sample and strictly increasing: samples taken in one batch are
                        # still delivered one after the other (the event axioms' timeDistinct)
                        last = max(time.monotonic_ns(), last + 1)
                        rinfo = ReceiveInfo(self._sender(sub, handle), seq, last)
                        try:
                            sub.callback(from_idl(s), rinfo)
                        except Exception:  # noqa: BLE001 — one bad callback must not stop delivery
                            _log.exception("DDS delivery on %s failed", sub.binding.ros_name)


def connect(name: str = "roscert", *, domain_id: int | None = None,
            latched: Iterable[str] = (), best_effort: Iterable[str] = ()) -> DdsTransport:
    """The DDS transport for a command-line run or a script (``roscert run … --dds``): installs
    :func:`loopback_config` in ``CYCLONEDDS_URI`` when it is unset — a set one is checked, never
    overridden, and a non-loopback one is refused — then opens a :class:`DdsTransport` on
    ``domain_id`` (default ``ROS_DOMAIN_ID``, else 0)."""
    ensure_loopback_env()
    return DdsTransport(name, domain_id=domain_id, latched=latched, best_effort=best_effort)


def benchmark_transport() -> DdsTransport:
    """The DDS transport ``benchmarks/ros.py`` runs its in-process figures on (``TRANSPORTS["dds"]``);
    the cross-process DDS figures are ``benchmarks/ros_dds.py``'s ``dds_figures()``."""
    return connect("roscert_bench")
