"""ROS 1 back end: a :class:`~roscert.ros._runner.Transport` over rospy and a real ``roscore``.

rospy (Debian's ros_comm) allows one ``init_node`` per process, so one :class:`Ros1Transport` per
process is the ROS node; every roscert location run in that process (controller, driver adapter,
simulated robot, monitor) publishes and subscribes through it. Messages between them still go through
TCPROS on loopback, exactly as between separate nodes (rospy has no intra-process shortcut).

The master is found from ``ROS_MASTER_URI`` (rospy's own rule); set ``ROS_IP=127.0.0.1`` to stay on
loopback.

Sequence numbers: publications are counted per ROS topic in this process (0, 1, …, the order of
``publish`` calls); on the receiving side each (caller id, topic) pair is counted in arrival order.
Subscribers use an unbounded queue so rospy drops nothing, and TCPROS is FIFO per connection, so the
two counts agree whenever the connection existed before the publisher's first message (the runners
wait for their subscribers before the first send). The receive side takes the sender's caller id from
rospy's connection header.
"""

from __future__ import annotations

import http.client
import socket
import threading
import time
import xmlrpc.client
from collections.abc import Callable, Mapping
from typing import Any

from roscert.errors import InputError, SpecError
from roscert.ros._runner import ReceiveInfo, RosData, TopicBinding

_SEQ_LOCK = threading.Lock()  # guards the two tables below (not held while publishing)
_SEQ: dict[str, int] = {}  # per-process publication counters, shared by every transport object
_TOPIC_LOCKS: dict[str, threading.Lock] = {}  # per topic: counter and publish under one lock


def _rospy() -> Any:
    try:
        import rospy
    except ImportError as exc:  # pragma: no cover - depends on the machine
        raise SpecError("rospy is not importable; install Debian's python3-rospy and let this "
                        "Python import it with the one .pth line of README step 5 (a file in "
                        "site-packages containing /usr/lib/python3/dist-packages)",
                        field="rospy", allowed="Debian ros_comm 1.15") from exc
    return rospy


def message_class(ros_type: str) -> Any:
    """The rospy (genpy) class of ``ros_type`` (``"geometry_msgs/Twist"``)."""
    import roslib.message

    cls = roslib.message.get_message_class(ros_type)
    if cls is None:
        raise InputError(f"unknown ROS 1 message type {ros_type!r}", field="ros_type",
                         allowed="an installed message type, e.g. geometry_msgs/Twist")
    return cls


def to_native(cls: Any, data: Mapping[str, Any]) -> Any:
    """Build a genpy message of class ``cls`` from neutral data (header stamps ``sec``/``nanosec``
    become ``genpy.Time``; ``seq`` is left for rospy to fill)."""
    import genpy

    msg = cls()
    for name, typ in zip(cls.__slots__, cls._slot_types, strict=True):
        if name not in data:
            continue
        v = data[name]
        if typ == "time" or typ == "duration":
            t = genpy.Time if typ == "time" else genpy.Duration
            setattr(msg, name, t(int(v["sec"]), int(v["nanosec"])))
        elif isinstance(v, Mapping):
            setattr(msg, name, to_native(type(getattr(msg, name)), v))
        else:
            setattr(msg, name, v)
    return msg


def from_native(msg: Any) -> dict[str, Any]:
    """Neutral data of a genpy message (``std_msgs/Header`` loses ``seq``; times become
    ``{"sec", "nanosec"}``)."""
    out: dict[str, Any] = {}
    for name, typ in zip(msg.__slots__, msg._slot_types, strict=True):
        v = getattr(msg, name)
        if typ == "time" or typ == "duration":
            out[name] = {"sec": int(v.secs), "nanosec": int(v.nsecs)}
        elif typ == "std_msgs/Header":
            out[name] = {"stamp": {"sec": int(v.stamp.secs), "nanosec": int(v.stamp.nsecs)},
                         "frame_id": v.frame_id}
        elif hasattr(v, "_slot_types"):
            out[name] = from_native(v)
        elif isinstance(v, tuple):
            out[name] = list(v)
        else:
            out[name] = v
    return out


_PROBE_TIMEOUT_S = 0.5  # seconds a liveness probe of the master may take


class Ros1Transport:
    """The process's ROS 1 node (rospy) as a :class:`~roscert.ros._runner.Transport`.

    ``node_name`` is used when this call initialises rospy (``anonymous`` appends a unique suffix); if
    rospy is already initialised in this process, that node is reused. Signal handlers are not
    installed (``disable_signals``) so the caller keeps control of Ctrl-C. ``master_timeout`` (seconds)
    bounds the wait for a ``roscore`` that is starting; with none listening (connection refused)
    the wait ends after :data:`MASTER_REFUSED_GRACE`. A malformed ``ROS_MASTER_URI`` or a master
    that does not answer is an :class:`InputError` naming ``ROS_MASTER_URI``.
    """

    def __init__(self, node_name: str = "roscert", *, anonymous: bool = False,
                 master_timeout: float = 10.0) -> None:
        rospy = _rospy()
        self._rospy = rospy
        master_uri()  # a malformed ROS_MASTER_URI is bad input even when the node is up already
        if not rospy.core.is_initialized():
            _wait_for_master(master_timeout)
            rospy.init_node(node_name, anonymous=anonymous, disable_signals=True)
        self.identity: str = rospy.get_name()
        self._pubs: dict[str, Any] = {}
        self._subs: list[Any] = []
        self._classes: dict[str, Any] = {}
        self._closed = False

    @staticmethod
    def now_ns() -> int:
        return time.monotonic_ns()

    def _class(self, binding: TopicBinding) -> Any:
        cls = self._classes.get(binding.ros_type)
        if cls is None:
            cls = self._classes[binding.ros_type] = message_class(binding.ros_type)
        return cls

    def advertise(self, binding: TopicBinding) -> None:
        if binding.ros_name in self._pubs:
            return
        cls = self._class(binding)
        # queue_size: asynchronous publishing (rospy's writer thread per connection), large enough
        # that a burst of delayed sends is never dropped
        self._pubs[binding.ros_name] = self._rospy.Publisher(binding.ros_name, cls, queue_size=1000)
        with _SEQ_LOCK:
            _SEQ.setdefault(binding.ros_name, 0)
            _TOPIC_LOCKS.setdefault(binding.ros_name, threading.Lock())

    def _publisher(self, binding: TopicBinding) -> Any:
        pub = self._pubs.get(binding.ros_name)
        if pub is None:
            raise SpecError(f"topic {binding.ros_name!r} was not advertised", field="ros_name",
                            allowed=", ".join(self._pubs) or "no advertised topic")
        return pub

    def prepare(self, binding: TopicBinding, data: dict[str, Any]) -> Any:
        """The genpy message for ``data`` on the advertised topic ``binding`` (built ahead of a
        delayed send; see :class:`~roscert.ros._runner.PreparingTransport`)."""
        self._publisher(binding)
        return to_native(self._class(binding), data)

    def publish_prepared(self, binding: TopicBinding, prepared: Any) -> int:
        """Publish a genpy message from :meth:`prepare`: rospy serialises it and queues the bytes
        for each connection's writer thread (``queue_size``), so the call does not wait for the
        socket. Returns the topic's sequence number."""
        pub = self._publisher(binding)
        # counter and publish under the topic's lock: seq order = wire order; other topics (the
        # driver's Twists, odometry) never wait for it
        with _TOPIC_LOCKS[binding.ros_name]:
            seq = _SEQ[binding.ros_name]
            _SEQ[binding.ros_name] = seq + 1
            pub.publish(prepared)
        return seq

    def publish(self, binding: TopicBinding, data: dict[str, Any]) -> int:
        return self.publish_prepared(binding, self.prepare(binding, data))

    def subscribe(self, binding: TopicBinding,
                  callback: Callable[[RosData, ReceiveInfo], None]) -> None:
        counts: dict[str, int] = {}
        lock = threading.Lock()

        def on_msg(msg: Any) -> None:
            arrival = time.monotonic_ns()
            sender = getattr(msg, "_connection_header", {}).get("callerid")
            with lock:
                key = sender or ""
                seq = counts.get(key, 0)
                counts[key] = seq + 1
            callback(from_native(msg), ReceiveInfo(sender, seq if sender else None, arrival))

        # queue_size=None: unbounded, rospy never drops (the FIFO/no-loss link of EOReliableDelivery)
        self._subs.append(self._rospy.Subscriber(binding.ros_name, self._class(binding), on_msg,
                                                 queue_size=None))

    def wait_for_subscribers(self, binding: TopicBinding, count: int, timeout: float) -> bool:
        pub = self._pubs[binding.ros_name]
        deadline = time.monotonic() + timeout
        while pub.get_num_connections() < count:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.005)
        return True

    def wait_for_publishers(self, binding: TopicBinding, count: int, timeout: float) -> bool:
        """Block until ``count`` publishers are connected to our subscriptions of ``binding``."""
        deadline = time.monotonic() + timeout
        subs = [s for s in self._subs if s.resolved_name == binding.ros_name]
        while not subs or min(s.get_num_connections() for s in subs) < count:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.005)
        return True

    def close(self) -> None:
        """Unregister this object's publishers and subscribers (the rospy node stays up: it can be
        initialised only once per process)."""
        if self._closed:
            return
        self._closed = True
        for s in self._subs:
            s.unregister()
        for p in self._pubs.values():
            p.unregister()
        self._subs.clear()
        self._pubs.clear()

    def master_lost(self, timeout: float = _PROBE_TIMEOUT_S) -> str | None:
        """``None`` while the ROS master answers within ``timeout`` seconds and still knows this
        node (``lookupNode``), else why not: rospy does not notice a lost master, and a restarted
        master does not know the node, so a live run must stop."""
        uri = master_uri()
        proxy = xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout))
        try:
            reply: Any = proxy.lookupNode(self.identity, self.identity)
        except (OSError, xmlrpc.client.Error, ValueError, LookupError, TypeError) as exc:
            return f"ROS master at {uri} does not answer ({type(exc).__name__}: {exc})"
        if not isinstance(reply, (list, tuple)) or not reply or reply[0] != 1:
            return (f"ROS master at {uri} no longer knows node {self.identity} (was it "
                    "restarted?)")
        return None

    def shutdown(self, reason: str = "roscert done") -> None:
        """Close and shut the process's rospy node down (irreversible for this process)."""
        self.close()
        self._rospy.signal_shutdown(reason)


MASTER_REFUSED_GRACE = 1.0
"""Seconds a refused connection to the master is retried. A ``roscore`` started just before answers
after about 0.5 s here; after this grace nothing is listening, so the wait ends at once instead of
running out ``master_timeout``."""

_PROBE_TIMEOUT = 0.5  # seconds per XML-RPC probe: a master that accepted but is slow is retried


class _TimeoutTransport(xmlrpc.client.Transport):
    """XML-RPC over HTTP with a socket timeout (``xmlrpc.client`` has none of its own)."""

    def __init__(self, timeout: float) -> None:
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host: Any) -> http.client.HTTPConnection:
        conn = super().make_connection(host)
        conn.timeout = self._timeout  # read by connect(), which the request makes after this
        return conn


def master_uri() -> str:
    """The master's URI by rospy's rule (``ROS_MASTER_URI``, else ``http://localhost:11311``),
    checked as rospy would (:func:`rosgraph.network.parse_http_host_and_port`, and an HTTP scheme);
    a malformed one is an :class:`InputError` naming ``ROS_MASTER_URI``."""
    import rosgraph
    import rosgraph.network

    uri: str = rosgraph.get_master_uri()
    try:
        rosgraph.network.parse_http_host_and_port(uri)
        # rosgraph accepts any scheme; XML-RPC (the master's protocol) is HTTP only
        if not uri.lower().startswith(("http://", "https://")):
            raise ValueError(uri)
    except ValueError:
        raise InputError(f"ROS_MASTER_URI: invalid master URI: {uri}", field="ROS_MASTER_URI",
                         allowed="http://HOST:PORT of a running roscore") from None
    return uri


def _wait_for_master(timeout: float) -> None:
    """Probe the master's XML-RPC ``getUri`` until it answers, for at most ``timeout`` seconds.

    A refused connection (no process on the port) is retried only for
    :data:`MASTER_REFUSED_GRACE` seconds, the time a just-started ``roscore`` needs to bind; an
    unresolvable host fails at once. Other failures (a master that accepted but has not answered
    yet) are retried up to ``timeout``. Each failure is an :class:`InputError` naming
    ``ROS_MASTER_URI``."""
    uri = master_uri()
    proxy = xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(_PROBE_TIMEOUT))
    allowed = "http://HOST:PORT of a running roscore, e.g. http://127.0.0.1:11311"
    start = time.monotonic()
    while True:
        try:
            reply: Any = proxy.getUri("/roscert_probe")  # [code, status message, URI]
            code = reply[0]
            if code == 1:
                return
            why = f"getUri answered code {code}"
        except ConnectionRefusedError:
            if time.monotonic() - start >= min(MASTER_REFUSED_GRACE, timeout):
                raise InputError(f"no ROS master at {uri}: connection refused (is roscore "
                                 "running, and does ROS_MASTER_URI name its port?)",
                                 field="ROS_MASTER_URI", allowed=allowed) from None
            why = "connection refused"
        except socket.gaierror as exc:
            raise InputError(f"no ROS master at {uri}: cannot resolve its host ({exc.strerror})",
                             field="ROS_MASTER_URI", allowed=allowed) from None
        except (OSError, xmlrpc.client.Error, ValueError, LookupError, TypeError) as exc:
            # not up yet, not answering, or not a master's reply: retried up to the timeout
            why = f"{type(exc).__name__}: {exc}"
        if time.monotonic() - start >= timeout:
            raise InputError(f"no ROS master at {uri} after {timeout} s ({why})",
                             field="ROS_MASTER_URI", allowed=allowed)
        time.sleep(0.05)
