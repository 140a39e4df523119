"""ROS 2 back end: a :class:`~roscert.ros._runner.Transport` over rclpy (a real ROS 2 node).

One :class:`Ros2Transport` is one rclpy node in a context of its own, spun by one executor thread;
every roscert location run in that process (controller, driver adapter, simulated robot, monitor)
publishes and subscribes through it, as with ROS 1. It is an ordinary ROS 2 node: it appears in
the node graph, takes the standard ``--ros-args`` (``-r __node:=NAME``, ``-r __ns:=/robot1``,
``-r cmd_vel:=…``, ``-p name:=value``), logs to ``/rosout``, and its topics are created with
*relative* names (``/cmd_vel`` → ``cmd_vel``) so that a namespace and remapping rules apply.

rclpy comes from PyPI (``roscert[ros2]``: ``ros-rclpy``, ``rmw_fastrtps_cpp``, the message
packages). Its wheels install top-level ``geometry_msgs``, ``nav_msgs``, … that shadow Debian's
ROS 1 packages, so ROS 2 runs in a Python environment of its own (``docs/ros-mapping.md``).

Loopback: when neither ``ROS_AUTOMATIC_DISCOVERY_RANGE`` nor ``FASTDDS_DEFAULT_PROFILES_FILE`` is
set, :func:`ensure_localhost_env` sets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (ROS 2's own
setting: discovery and traffic stay on this machine). A value the user set is respected.

QoS: reliable, volatile, keep-*all* history on roscert's own endpoints, so the link is loss-free
and FIFO, which the runner's cause linking relies on (peers with the default keep-last 10 still
match: history is not a requested/offered policy). Topics named in ``best_effort`` are read
best-effort (ROS 2's sensor-data QoS, e.g. some robots' ``/odom``). A volatile reader receives only
what is published after it matched: a peer must wait for the match (``get_subscription_count``)
before its first goal, as RViz2 does by being up long before the click.

Receive information: ``sender`` is this transport's :attr:`identity` for its own publishers
(matched by publisher GID in the graph), else ``ros2:/namespace/node`` of the publishing node
(or ``ros2:gid:…`` when the graph does not know it); ``seq`` is the middleware's publication
sequence number minus one (0, 1, … per publisher, equal to :meth:`publish`'s return value for
roscert's own writes).
"""

from __future__ import annotations

import importlib
import logging
import os
import threading
import time
from collections.abc import Callable, Iterable, Mapping, MutableMapping, Sequence
from typing import Any

from roscert.errors import InputError, SpecError
from roscert.ros._runner import ReceiveInfo, RosData, TopicBinding

_log = logging.getLogger("roscert.ros.ros2")

RANGE_ENV = "ROS_AUTOMATIC_DISCOVERY_RANGE"
"""ROS 2's discovery range variable (``LOCALHOST``, ``SUBNET``, ``OFF``, ``SYSTEM_DEFAULT``)."""

PROFILES_ENV = "FASTDDS_DEFAULT_PROFILES_FILE"
"""Fast DDS's XML profile variable (a user's own transport configuration)."""


def rclpy_module() -> Any:
    """``rclpy``, or a :class:`SpecError` saying how to get it."""
    try:
        import rclpy
    except ImportError as exc:
        raise SpecError("rclpy is not importable in this Python; install roscert[ros2] "
                        "(ros-rclpy, ros-rmw-fastrtps-cpp and the message packages from PyPI) "
                        "in a venv of its own (its packages shadow Debian's ROS 1 ones)",
                        field="rclpy", allowed="ros-rclpy >= 9.1 (ROS 2 Kilted wheels)") from exc
    return rclpy


def ensure_localhost_env(env: MutableMapping[str, str] | None = None) -> str:
    """Keep ROS 2 on this machine unless the user chose otherwise: set
    ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` when neither it nor a Fast DDS profile file is
    set. Returns the range in force (``"profile file"`` when a profile file decides)."""
    env = os.environ if env is None else env
    if env.get(RANGE_ENV, "").strip():
        return env[RANGE_ENV].strip()
    if env.get(PROFILES_ENV, "").strip():
        return "profile file"
    env[RANGE_ENV] = "LOCALHOST"
    return "LOCALHOST"


def message_class(ros_type: str) -> Any:
    """The rclpy message class of ``ros_type`` (``"geometry_msgs/Twist"``)."""
    pkg, _, name = ros_type.partition("/")
    try:
        cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError):
        raise InputError(f"unknown ROS 2 message type {ros_type!r}", field="ros_type",
                         allowed="an installed message type, e.g. geometry_msgs/Twist") from None
    if not hasattr(cls, "get_fields_and_field_types"):  # a ROS 1 (genpy) class of the same name
        raise SpecError(f"{pkg}.msg.{name} is a ROS 1 message class, not a ROS 2 one: this "
                        "Python sees Debian's ROS 1 packages first", field="ros_type",
                        allowed="a Python environment with roscert[ros2] and without ROS 1")
    return cls


def to_native(cls: Any, data: Mapping[str, Any]) -> Any:
    """Build an rclpy message of class ``cls`` from neutral data (fields by name, nested
    messages as mappings; ``builtin_interfaces/Time`` is ``{"sec", "nanosec"}``)."""
    msg = cls()
    fields = cls.get_fields_and_field_types()
    for name, v in data.items():
        if name not in fields:
            raise InputError(f"{cls.__name__} has no field {name!r}", field=name,
                             allowed=", ".join(fields))
        if isinstance(v, Mapping):
            setattr(msg, name, to_native(type(getattr(msg, name)), v))
        else:
            setattr(msg, name, v)
    return msg


def from_native(msg: Any) -> dict[str, Any]:
    """Neutral data of an rclpy message (arrays become lists of Python numbers)."""
    out: dict[str, Any] = {}
    for name in msg.get_fields_and_field_types():
        v = getattr(msg, name)
        if hasattr(v, "get_fields_and_field_types"):
            out[name] = from_native(v)
        elif hasattr(v, "tolist"):  # numpy array (fixed-size numeric arrays)
            out[name] = v.tolist()
        elif isinstance(v, (list, tuple)):
            out[name] = [from_native(x) if hasattr(x, "get_fields_and_field_types") else x
                         for x in v]
        else:
            out[name] = v
    return out


def wire_name(ros_name: str) -> str:
    """The name a binding's topic is created with: relative (``/cmd_vel`` → ``cmd_vel``), so the
    node's namespace and ``-r from:=to`` rules apply as they do to any ROS 2 node."""
    return ros_name.lstrip("/")


class Ros2Transport:
    """The process's ROS 2 node (rclpy) as a :class:`~roscert.ros._runner.Transport`.

    ``node_name`` — the node's default name (``--ros-args -r __node:=…`` overrides it);
    ``args`` — the process's ROS arguments (``["--ros-args", "-r", "__ns:=/robot1", …]``),
    parsed by rcl; ``domain_id`` — default ``ROS_DOMAIN_ID``; ``best_effort`` — ROS names read
    best-effort. Parameters given with ``-p`` are declared automatically and read with
    :meth:`parameter`. rclpy's own signal handlers are not installed: the caller keeps control
    of SIGINT/SIGTERM. A bad argument is an :class:`InputError` naming ``--ros-args``.
    """

    def __init__(self, node_name: str = "roscert", *, args: Sequence[str] | None = None,
                 domain_id: int | None = None, best_effort: Iterable[str] = ()) -> None:
        rclpy = rclpy_module()
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        ensure_localhost_env()
        argv = ["roscert", *(args or ())]
        self._context = rclpy.Context()
        try:
            rclpy.init(args=argv, context=self._context, domain_id=domain_id,
                       signal_handler_options=SignalHandlerOptions.NO)
        except Exception as exc:  # rcl's argument parser: RCLError and friends
            raise InputError(f"--ros-args: {exc}".splitlines()[0], field="--ros-args",
                             allowed="-r FROM:=TO, -r __node:=NAME, -r __ns:=/NS, "
                                     "-p NAME:=VALUE") from None
        try:
            self.node = Node(node_name, context=self._context,
                             automatically_declare_parameters_from_overrides=True)
        except Exception as exc:  # an invalid node name or namespace
            self._context.try_shutdown()
            raise InputError(f"ROS 2 node: {exc}".splitlines()[0], field="--ros-args",
                             allowed="a valid node name and an absolute namespace") from None
        self.identity: str = f"ros2:{self.node.get_fully_qualified_name()}"
        self._best_effort = frozenset(wire_name(n) for n in best_effort)
        self._lock = threading.Lock()
        self._pubs: dict[str, tuple[Any, threading.Lock]] = {}
        self._seq: dict[str, int] = {}
        self._subs: list[Any] = []
        self._classes: dict[str, Any] = {}
        self._own_gids: set[bytes] = set()
        self._senders: dict[bytes, str] = {}
        self._closed = False
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name="roscert-rclpy", daemon=True)
        self._thread.start()

    # -- Transport protocol -------------------------------------------------------------------

    @staticmethod
    def now_ns() -> int:
        return time.monotonic_ns()

    def parameter(self, name: str) -> Any:
        """The value of node parameter ``name`` (given with ``--ros-args -p name:=value``), or
        ``None`` when it was not given."""
        if not self.node.has_parameter(name):
            return None
        return self.node.get_parameter(name).value

    @property
    def logger(self) -> Any:
        """The node's rclpy logger (stderr and ``/rosout``)."""
        return self.node.get_logger()

    def _class(self, binding: TopicBinding) -> Any:
        cls = self._classes.get(binding.ros_type)
        if cls is None:
            cls = self._classes[binding.ros_type] = message_class(binding.ros_type)
        return cls

    def _qos(self, name: str) -> Any:
        from rclpy.qos import (
            DurabilityPolicy,
            HistoryPolicy,
            QoSProfile,
            ReliabilityPolicy,
        )

        return QoSProfile(history=HistoryPolicy.KEEP_ALL,
                          reliability=(ReliabilityPolicy.BEST_EFFORT if name in self._best_effort
                                       else ReliabilityPolicy.RELIABLE),
                          durability=DurabilityPolicy.VOLATILE)

    def advertise(self, binding: TopicBinding) -> None:
        """Create the publisher of ``binding`` (idempotent)."""
        with self._lock:
            self._check_open()
            if binding.ros_name in self._pubs:
                return
            pub = self.node.create_publisher(self._class(binding), wire_name(binding.ros_name),
                                             self._qos(""))
            self._pubs[binding.ros_name] = (pub, threading.Lock())
            self._seq[binding.ros_name] = 0
            me, ns = self.node.get_name(), self.node.get_namespace()
            for ep in self.node.get_publishers_info_by_topic(pub.topic_name):
                if ep.node_name == me and ep.node_namespace == ns:
                    self._own_gids.add(bytes(ep.endpoint_gid))

    def resolved_name(self, binding: TopicBinding) -> str:
        """The full ROS 2 name ``binding`` is published on (after namespace and remapping)."""
        return str(self.node.resolve_topic_name(wire_name(binding.ros_name)))

    def prepare(self, binding: TopicBinding, data: dict[str, Any]) -> Any:
        """The rclpy message for ``data`` on the advertised topic ``binding`` (built ahead of a
        delayed send; see :class:`~roscert.ros._runner.PreparingTransport`)."""
        if binding.ros_name not in self._pubs:
            raise SpecError(f"topic {binding.ros_name!r} was not advertised", field="ros_name",
                            allowed=", ".join(self._pubs) or "no advertised topic")
        return to_native(self._class(binding), data)

    def publish_prepared(self, binding: TopicBinding, prepared: Any) -> int:
        """Publish a message from :meth:`prepare`; returns the topic's sequence number."""
        pub, lock = self._pubs[binding.ros_name]
        with lock:  # seq order = wire order (one write = one publication sequence number)
            self._check_open()
            seq = self._seq[binding.ros_name]
            pub.publish(prepared)
            self._seq[binding.ros_name] = seq + 1
        return seq

    def publish(self, binding: TopicBinding, data: dict[str, Any]) -> int:
        return self.publish_prepared(binding, self.prepare(binding, data))

    def subscribe(self, binding: TopicBinding,
                  callback: Callable[[RosData, ReceiveInfo], None]) -> None:
        """Deliver each message on ``binding`` as ``callback(data, info)`` on the executor
        thread."""
        counts: dict[bytes, int] = {}

        def on_msg(msg: Any, info: Any) -> None:
            arrival = time.monotonic_ns()
            gid = bytes(info.get("publisher_gid", {}).get("data", b""))
            psn = info.get("publication_sequence_number")
            if psn is not None:
                seq = int(psn) - 1
            else:
                seq = counts.get(gid, 0)
                counts[gid] = seq + 1
            try:
                callback(from_native(msg), ReceiveInfo(self._sender(gid, binding), seq, arrival))
            except Exception:  # noqa: BLE001 — one bad delivery must not stop the executor
                _log.exception("ROS 2 delivery on %s failed", binding.ros_name)

        name = wire_name(binding.ros_name)
        with self._lock:
            self._check_open()
            self._subs.append(self.node.create_subscription(self._class(binding), name, on_msg,
                                                            self._qos(name)))

    def wait_for_subscribers(self, binding: TopicBinding, count: int, timeout: float) -> bool:
        pub = self._pubs[binding.ros_name][0]
        deadline = time.monotonic() + timeout
        while pub.get_subscription_count() < count:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.005)
        return True

    def wait_for_publishers(self, binding: TopicBinding, count: int, timeout: float) -> bool:
        """Block until ``count`` publishers are matched with our subscriptions of ``binding``."""
        resolved = self.resolved_name(binding)
        deadline = time.monotonic() + timeout
        while True:
            subs = [s for s in self._subs if s.topic_name == resolved]
            if subs and min(s.get_publisher_count() for s in subs) >= count:
                return True
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.005)

    def close(self) -> None:
        """Stop the executor thread, destroy the node and shut its context down. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._thread.join(5.0)
        self._executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        self._context.try_shutdown()

    # -- internals ----------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise SpecError("ROS 2 transport is closed", field="transport",
                            allowed="an open transport")

    def _spin(self) -> None:
        while not self._closed and self._context.ok():
            try:
                self._executor.spin_once(timeout_sec=0.05)
            except Exception:  # noqa: BLE001 — shut down under us, or a callback's error
                if self._closed or not self._context.ok():
                    return
                _log.exception("rclpy executor")

    def _sender(self, gid: bytes, binding: TopicBinding) -> str | None:
        if not gid:
            return None
        if gid in self._own_gids:
            return self.identity
        known = self._senders.get(gid)
        if known is not None:
            return known
        try:
            for ep in self.node.get_publishers_info_by_topic(self.resolved_name(binding)):
                # a node's name reaches the graph after its endpoints do: until then rmw
                # reports _NODE_NAME_UNKNOWN_, and the GID stands in (not cached)
                if bytes(ep.endpoint_gid) == gid and not ep.node_name.startswith("_NODE_"):
                    sender = f"ros2:{ep.node_namespace.rstrip('/')}/{ep.node_name}"
                    self._senders[gid] = sender
                    return sender
        except Exception:  # noqa: BLE001 — the graph query is best effort
            pass
        return f"ros2:gid:{gid.hex()}"
