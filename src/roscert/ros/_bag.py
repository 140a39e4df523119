"""Bag recording of live runs: rosbag1 ``.bag``, rosbag2 directories and single ``.mcap`` files.

The format is chosen by the path: ``*.bag`` → rosbag1 (``rosbags.rosbag1``, ROS 1 serialisation,
readable by Debian's ``rosbag``); ``*.mcap`` → one MCAP file (``mcap`` library, ROS 2 CDR with
``ros2msg`` schemas, as ``ros2 bag`` writes it); anything else → a rosbag2 directory
(``rosbags.rosbag2``, sqlite3 storage, CDR). Messages are the neutral
:data:`~roscert.ros._runner.RosData` of the runner; types come from the ``rosbags`` type stores
(Noetic for ROS 1, Humble for ROS 2).

:class:`RecordingTransport` taps a transport: every message published through it, and every message
received from an outside peer (another identity), is kept once with its wall-clock time
(``time.time_ns()``, the ROS time of a bag) and written by :meth:`RecordingTransport.write`.
So that a long run's memory does not grow, the messages are streamed as they pass to a spool file
(JSON Lines ``{"ros_name", "ros_type", "time_ns", "data"}`` after a ``roscert.wire`` header, by
:class:`~roscert.loe.JsonlAppender` on its own thread) and read back for the bag.
"""

from __future__ import annotations

import json
import os
import tempfile
import threading
import time
from collections import deque
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from roscert._io import atomic_output_path, open_input
from roscert.errors import InputError
from roscert.loe import JsonlAppender, complete_lines
from roscert.ros._runner import ReceiveInfo, RosData, TopicBinding, Transport


@dataclass(frozen=True, slots=True)
class BagMessage:
    """One recorded message: ROS topic, ROS 1 type name, wall-clock time (ns), neutral data."""

    ros_name: str
    ros_type: str
    time_ns: int
    data: dict[str, Any]


def bag_format(path: str | Path) -> str:
    """``"rosbag1"``, ``"mcap"`` or ``"rosbag2"`` by the path's extension."""
    p = str(path)
    if p.endswith(".bag"):
        return "rosbag1"
    if p.endswith(".mcap"):
        return "mcap"
    return "rosbag2"


def _store(ros1: bool) -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)


def _typename(ros_type: str) -> str:
    pkg, name = ros_type.split("/")
    return f"{pkg}/msg/{name}"


def _to_bag(ts: Any, typename: str, data: Mapping[str, Any]) -> Any:
    import numpy as np
    from rosbags.interfaces import Nodetype

    if typename not in ts.fielddefs:
        raise InputError(f"type {typename!r} is not in the rosbags type store", field="ros_type",
                         allowed="a standard ROS message type")
    _, fields = ts.fielddefs[typename]
    kwargs: dict[str, Any] = {}
    for name, (nt, detail) in fields:
        v = data.get(name)
        if nt == Nodetype.NAME:
            kwargs[name] = _to_bag(ts, detail, v or {})
        elif nt == Nodetype.BASE:
            base = detail[0]
            kwargs[name] = v if v is not None else ("" if base == "string" else 0)
        else:
            kwargs[name] = np.array(v if v is not None else [], dtype=np.float64)
    return ts.types[typename](**kwargs)


def _from_bag(msg: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in msg.__dataclass_fields__:
        if name == "__msgtype__":
            continue
        v = getattr(msg, name)
        if hasattr(v, "__dataclass_fields__"):
            out[name] = _from_bag(v)
        elif hasattr(v, "tolist"):
            out[name] = v.tolist()
        else:
            out[name] = v
    if msg.__msgtype__ == "std_msgs/msg/Header":
        out.pop("seq", None)  # neutral headers carry no seq (ROS 2 has none)
    return out


def write_bag(path: str | Path, messages: Iterable[BagMessage]) -> int:
    """Write ``messages`` to ``path`` in the format its extension names; returns the count."""
    fmt = bag_format(path)
    msgs = sorted(messages, key=lambda m: m.time_ns)
    path = Path(path)
    if path.exists():
        raise InputError(f"{path} exists", field="record", allowed="a path that does not exist")
    # atomically: a run killed while writing leaves no bag at all, never half of one
    with atomic_output_path(path, replace=False) as tmp:
        return _write_bag_to(tmp, fmt, msgs)


def _write_bag_to(path: Path, fmt: str, msgs: list[BagMessage]) -> int:
    if fmt == "mcap":
        return _write_mcap(path, msgs)
    ts = _store(fmt == "rosbag1")
    if fmt == "rosbag1":
        from rosbags.rosbag1 import Writer as Writer1

        with Writer1(path) as w1:
            conns1: dict[str, Any] = {}
            for m in msgs:
                tn = _typename(m.ros_type)
                if m.ros_name not in conns1:
                    conns1[m.ros_name] = w1.add_connection(m.ros_name, tn, typestore=ts)
                w1.write(conns1[m.ros_name], m.time_ns,
                         ts.serialize_ros1(_to_bag(ts, tn, m.data), tn))
        return len(msgs)
    from rosbags.rosbag2 import Writer as Writer2

    with Writer2(path, version=8) as w2:
        conns2: dict[str, Any] = {}
        for m in msgs:
            tn = _typename(m.ros_type)
            if m.ros_name not in conns2:
                conns2[m.ros_name] = w2.add_connection(m.ros_name, tn, typestore=ts)
            w2.write(conns2[m.ros_name], m.time_ns, ts.serialize_cdr(_to_bag(ts, tn, m.data), tn))
    return len(msgs)


def _write_mcap(path: Path, msgs: list[BagMessage]) -> int:
    from mcap.writer import Writer

    ts = _store(False)
    with path.open("wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="roscert")
        channels: dict[str, int] = {}
        for m in msgs:
            tn = _typename(m.ros_type)
            if m.ros_name not in channels:
                msgdef, _ = ts.generate_msgdef(tn, ros_version=2)
                sid = w.register_schema(name=tn, encoding="ros2msg", data=msgdef.encode())
                channels[m.ros_name] = w.register_channel(topic=m.ros_name, message_encoding="cdr",
                                                          schema_id=sid)
            w.add_message(channel_id=channels[m.ros_name], log_time=m.time_ns,
                          publish_time=m.time_ns,
                          data=bytes(ts.serialize_cdr(_to_bag(ts, tn, m.data), tn)))
        w.finish()  # type: ignore[no-untyped-call]
    return len(msgs)


def _ros1_type(typename: str) -> str:
    pkg, _, name = typename.split("/")
    return f"{pkg}/{name}"


def read_bag(path: str | Path) -> list[BagMessage]:
    """All messages of a bag written by :func:`write_bag` (or by ROS tools), in time order.
    A file the bag libraries cannot read (truncated, corrupt, unknown types) is an
    :class:`InputError` naming the path and the library's reason."""
    return list(iter_bag(path))


def iter_bag(path: str | Path, topics: Collection[str] | None = None) -> Iterator[BagMessage]:
    """The messages of a bag on ``topics`` (default: all), in the bag's order, one at a time:
    only those topics are deserialised, and memory does not grow with the bag. Errors as
    :func:`read_bag`'s (raised when iteration reaches them)."""
    fmt = bag_format(path)
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path} does not exist", field="path", allowed="an existing bag")
    if fmt != "rosbag2":  # one file (a rosbag2 bag is a directory): refuse a FIFO or a device
        open_input(path, field="path", allowed=f"a {fmt} bag file").close()
    wanted = None if topics is None else frozenset(topics)
    try:
        yield from _iter_bag(path, fmt, wanted)
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 — any failure of a bag parser means a malformed file
        why = " ".join(str(exc).split())[:200] or "no details"
        raise InputError(f"{path}: not a readable {fmt} bag ({type(exc).__name__}: {why})",
                         field="path", allowed=f"a complete {fmt} bag") from None


def _iter_bag(path: Path, fmt: str, topics: frozenset[str] | None) -> Iterator[BagMessage]:
    if fmt == "mcap":
        from mcap.reader import make_reader

        ts = _store(False)
        with path.open("rb") as f:
            for schema, channel, message in make_reader(f).iter_messages(
                    topics=None if topics is None else sorted(topics)):
                assert schema is not None
                msg = ts.deserialize_cdr(message.data, schema.name)
                yield BagMessage(channel.topic, _ros1_type(schema.name), message.log_time,
                                 _from_bag(msg))
        return
    if fmt == "rosbag1":
        from rosbags.rosbag1 import Reader as Reader1

        ts = _store(True)
        with Reader1(path) as r1:
            conns = [c for c in r1.connections if topics is None or c.topic in topics]
            if not conns:
                return
            for conn, t, raw in r1.messages(connections=conns):
                msg = ts.deserialize_ros1(raw, conn.msgtype)
                yield BagMessage(conn.topic, _ros1_type(conn.msgtype), t, _from_bag(msg))
        return
    from rosbags.rosbag2 import Reader as Reader2

    ts = _store(False)
    with Reader2(path) as r2:
        conns2 = [c for c in r2.connections if topics is None or c.topic in topics]
        if not conns2:
            return
        for conn, t, raw in r2.messages(connections=conns2):
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            yield BagMessage(conn.topic, _ros1_type(conn.msgtype), t, _from_bag(msg))


_WIRE_HEADER = json.dumps({"format": "roscert.wire", "version": 1}, separators=(",", ":")) + "\n"
_WIRE_KEYS = frozenset(("ros_name", "ros_type", "time_ns", "data"))
SEEN_KEPT = 4096
"""How many recent wire keys :class:`RecordingTransport` remembers to record a message delivered
to several of its subscribers once (the copies arrive together)."""


def _wire_to_json(m: BagMessage) -> dict[str, Any]:
    return {"ros_name": m.ros_name, "ros_type": m.ros_type, "time_ns": m.time_ns, "data": m.data}


@dataclass(frozen=True)
class _RecoveredWire:
    messages: tuple[BagMessage, ...]
    complete_bytes: int
    torn_bytes: int


def _recover_wire(path: str | os.PathLike[str]) -> _RecoveredWire:
    """The messages of a spool file (every complete line, strictly; a torn tail set aside)."""
    data, torn = complete_lines(path, _WIRE_HEADER, "wire")
    lines = data.splitlines()
    if lines and lines[0].decode("utf-8", "replace") + "\n" != _WIRE_HEADER:
        raise InputError(f"{path}: line 1 is not a wire header", field="line 1: format",
                         allowed="a roscert.wire spool file")
    out = []
    for n, raw in enumerate(lines[1:], start=2):
        try:
            obj = json.loads(raw)
        except ValueError:
            obj = None
        if (not isinstance(obj, dict) or obj.keys() != _WIRE_KEYS
                or not isinstance(obj["ros_name"], str) or not isinstance(obj["ros_type"], str)
                or isinstance(obj["time_ns"], bool) or not isinstance(obj["time_ns"], int)
                or not isinstance(obj["data"], dict)):
            raise InputError(f"{path}: line {n} is not a recorded message", field=f"line {n}",
                             allowed="an object with keys " + ", ".join(sorted(_WIRE_KEYS)))
        out.append(BagMessage(obj["ros_name"], obj["ros_type"], obj["time_ns"], obj["data"]))
    return _RecoveredWire(tuple(out), len(data), torn)


class RecordingTransport:
    """A :class:`~roscert.ros._runner.Transport` that forwards to ``inner`` and keeps every message
    on the wire once (our publications, and receptions from other identities), streamed to
    ``spool`` (default: a temporary file kept while this object lives; module docstring).
    :attr:`messages` reads them back; :attr:`recorded` counts them."""

    def __init__(self, inner: Transport, *, spool: str | os.PathLike[str] | None = None) -> None:
        self.inner = inner
        self.identity = inner.identity
        self._lock = threading.Lock()
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        if spool is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="roscert-record-")
            spool = Path(self._tmp.name) / "wire.jsonl"
        self.spool = Path(spool)
        self._writer = JsonlAppender(self.spool, header_line=_WIRE_HEADER, encode=_wire_to_json,
                                     recover=_recover_wire, replace=True, background=True)
        self._writer_closed = False
        self.recorded = 0
        self._seen: set[tuple[str | None, str, int | None]] = set()
        self._seen_order: deque[tuple[str | None, str, int | None]] = deque()

    @property
    def messages(self) -> list[BagMessage]:
        """Every message recorded so far (recording order), read back from :attr:`spool`."""
        self._writer.flush(sync=False)
        return list(_recover_wire(self.spool).messages)

    def _keep(self, m: BagMessage) -> None:
        # (lock held)
        self._writer.append(m)
        self.recorded += 1

    def now_ns(self) -> int:
        return self.inner.now_ns()

    def advertise(self, binding: TopicBinding) -> None:
        self.inner.advertise(binding)

    def publish(self, binding: TopicBinding, data: dict[str, Any]) -> int:
        seq = self.inner.publish(binding, data)
        with self._lock:
            self._keep(BagMessage(binding.ros_name, binding.ros_type, time.time_ns(), data))
        return seq

    def subscribe(self, binding: TopicBinding,
                  callback: Callable[[RosData, ReceiveInfo], None]) -> None:
        def tap(data: RosData, info: ReceiveInfo) -> None:
            if info.sender != self.identity:
                key = (info.sender, binding.ros_name, info.seq)
                with self._lock:
                    new = info.seq is None or key not in self._seen
                    if new and info.seq is not None:
                        self._seen.add(key)
                        self._seen_order.append(key)
                        if len(self._seen_order) > SEEN_KEPT:
                            self._seen.discard(self._seen_order.popleft())
                    if new:
                        self._keep(BagMessage(binding.ros_name, binding.ros_type,
                                              time.time_ns(), dict(data)))
            callback(data, info)

        self.inner.subscribe(binding, tap)

    def wait_for_subscribers(self, binding: TopicBinding, count: int, timeout: float) -> bool:
        return self.inner.wait_for_subscribers(binding, count, timeout)

    def close(self) -> None:
        """Close ``inner`` and the spool (still readable through :attr:`messages`). Idempotent."""
        self.inner.close()
        if not self._writer_closed:
            self._writer_closed = True
            self._writer.close()

    def discard(self) -> None:
        """Close, then remove the temporary spool directory (when this object made it): the
        end of a run, once the bag is written. Idempotent."""
        self.close()
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def write(self, path: str | Path) -> int:
        """Write everything recorded so far to ``path`` (format by extension)."""
        return write_bag(path, self.messages)
