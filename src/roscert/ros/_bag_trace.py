"""A recorded run as one :class:`~roscert.loe.Trace` plus its odometry: from a roscert JSON Lines
trace (``roscert run --trace FILE``) or from a bag (``roscert run --record FILE``: ``.bag``,
``.mcap`` or a rosbag2 directory), so that the same checkers (``roscert check-trace``) judge a
simulated, a live and a recorded run (design §1).

**What a roscert bag holds.** Every message on the wire once (:class:`~roscert.ros._bag.
RecordingTransport`), and the run's trace on the topic :data:`TRACE_TOPIC` (``std_msgs/String``):
the first message is a header ``{"format": "roscert.trace", "version": 1, "epoch_wall_ns": N}``,
then one message per event whose ``data`` is the event's JSON Lines object
(:func:`roscert.loe.event_to_json` — the trace file's own codec, not a second one) and whose log
time is the event's time on the wall clock. Event times are the exact rationals of the JSON; the
wire alone could not give them (a bag sees each message once, not each receive, and a receive is a
*dequeue* at the subscriber). ``epoch_wall_ns`` is the wall-clock (ROS time) reading of the
trace's time 0, so the odometry stream (``nav_msgs/Odometry`` on ``/odom``, converted with
:func:`~roscert.ros.odometry_sample`) is put on the trace's time axis exactly:
``t = (stamp_ns − epoch_wall_ns) / 10⁹`` seconds. Samples stamped before time 0 precede the run
and are left out.

**Odometry beside a JSON Lines trace.** A trace file holds events only; ``roscert run --trace
FILE`` writes the odometry it received beside it, to :func:`odometry_path` ``(FILE)``
(``run.jsonl`` → ``run.odom.jsonl``): a header ``{"format": "roscert.odometry", "version": 1}``,
then one object per sample ``{"time", "x", "y", "theta", "v", "omega", "stamp_ns"}`` with exact
``"p/q"`` rationals (seconds on the trace's clock — the arrival time —, metres, radians, m/s,
rad/s) and the header stamp in nanoseconds.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

from roscert._io import atomic_writer, read_input_text
from roscert.errors import InputError
from roscert.loe import (
    Event,
    EventKind,
    JsonlAppender,
    Loc,
    Topic,
    Trace,
    complete_lines,
    decode_rational,
    encode_rational,
    event_to_json,
    iter_jsonl_lines,
    iter_trace_by_time,
    mk_imm_mesg,
    read_jsonl,
)
from roscert.ros._bag import BagMessage, iter_bag
from roscert.ros._convert import OdomSample, odometry_sample
from roscert.ros._runner import NS_PER_S, Clock

TRACE_TOPIC = "/roscert/trace"
"""The bag topic carrying the run's trace (``std_msgs/String``, one JSON object per message)."""
TRACE_TYPE = "std_msgs/String"
ODOM_TOPIC = "/odom"
"""Where the odometry stream is read from a bag (``nav_msgs/Odometry``, ``LoopNames.odom``)."""

_TRACE_FORMAT = "roscert.trace"
_TRACE_VERSION = 1
_ODOM_FORMAT = "roscert.odometry"
_ODOM_VERSION = 1

OdomRecord = tuple[Fraction, OdomSample]
"""One odometry sample on the trace's time axis: ``(t seconds, sample)``."""


@dataclass(frozen=True)
class RecordedRun:
    """A run to check: its ``trace``, its ``odometry`` (time order; empty when none was recorded)
    and ``source`` (the file it came from and how, for messages)."""

    trace: Trace
    odometry: tuple[OdomRecord, ...]
    source: str
    trace_topic: bool = True
    """``False`` for a run rebuilt from its ROS topics alone (:func:`topics_run`): its trace holds
    only the receives the topics show, without send events or cause links."""


def wall_epoch_ns(clock: Clock) -> int:
    """The wall-clock reading (``time.time_ns()``, the ROS time of a bag) of ``clock``'s time 0:
    now on the wall clock minus the time elapsed on ``clock`` since its epoch."""
    return time.time_ns() - (clock.now_ns() - clock.epoch_ns)


def trace_bag_messages(trace: Trace, epoch_wall_ns: int) -> list[BagMessage]:
    """The bag messages carrying ``trace`` on :data:`TRACE_TOPIC` (see the module notes): a
    header, then the events in time order, each logged at ``epoch_wall_ns`` + its time (rounded
    to the nanosecond only for the log time; the exact time is in the message)."""
    if isinstance(epoch_wall_ns, bool) or not isinstance(epoch_wall_ns, int) or epoch_wall_ns < 0:
        raise InputError(f"epoch_wall_ns must be an integer >= 0, got {epoch_wall_ns!r}",
                         field="epoch_wall_ns", allowed="nanoseconds since the Unix epoch")
    dumps = json.JSONEncoder(separators=(",", ":"), ensure_ascii=False).encode
    head = {"format": _TRACE_FORMAT, "version": _TRACE_VERSION, "epoch_wall_ns": epoch_wall_ns}
    out = [BagMessage(TRACE_TOPIC, TRACE_TYPE, epoch_wall_ns, {"data": dumps(head)})]
    for e in iter_trace_by_time(trace):
        out.append(BagMessage(TRACE_TOPIC, TRACE_TYPE, epoch_wall_ns + round(e.time * NS_PER_S),
                              {"data": dumps(event_to_json(e))}))
    return out


def bag_run(path: str | os.PathLike[str], *, odom_topic: str = ODOM_TOPIC) -> RecordedRun:
    """Read a bag written by ``roscert run --record`` (any of the three formats) as a
    :class:`RecordedRun`. A bag without the trace topic (e.g. one recorded by ``rosbag record``
    alone) is an :class:`InputError`: its receive times are not in it."""
    msgs = list(iter_bag(Path(path), {TRACE_TOPIC, odom_topic}))
    lines = [m for m in msgs if m.ros_name == TRACE_TOPIC]
    if not lines:
        raise InputError(f"{path}: the bag has no {TRACE_TOPIC} topic, so it holds no receive "
                         "times", field="path",
                         allowed="a bag recorded with `roscert run … --record FILE`")
    bad = [m for m in lines if m.ros_type != TRACE_TYPE or not isinstance(m.data.get("data"), str)]
    if bad:
        raise InputError(f"{path}: {TRACE_TOPIC} has type {bad[0].ros_type}", field=TRACE_TOPIC,
                         allowed=TRACE_TYPE)
    head = _header(lines[0].data["data"], str(path))
    epoch = head["epoch_wall_ns"]
    name = f"{path}:{TRACE_TOPIC}"
    # the header is handed to the trace decoder in the trace file's own form
    std_head = json.dumps({"format": _TRACE_FORMAT, "version": _TRACE_VERSION}).encode()
    raw = [std_head, *(m.data["data"].encode("utf-8") for m in lines[1:])]
    trace = Trace(iter_jsonl_lines(raw, name))
    codec = odometry_sample()
    odom: list[OdomRecord] = []
    for i, m in enumerate(x for x in msgs if x.ros_name == odom_topic):
        if m.ros_type != "nav_msgs/Odometry":
            raise InputError(f"{path}: {odom_topic} has type {m.ros_type}", field=odom_topic,
                             allowed="nav_msgs/Odometry")
        try:
            s = codec.from_ros(m.data)
        except (KeyError, TypeError) as exc:
            raise InputError(f"{path}: {odom_topic} message {i} is malformed ({exc!r})",
                             field=odom_topic, allowed="nav_msgs/Odometry") from None
        if s.stamp_ns >= epoch:
            odom.append((Fraction(s.stamp_ns - epoch, NS_PER_S), s))
    odom.sort(key=lambda r: r[0])
    return RecordedRun(trace, tuple(odom), f"bag {path}")


GOAL_TOPICS = ("/move_base_simple/goal", "/goal_pose")
"""The goal topics :func:`topics_run` reads (RViz's and RViz2's)."""
CMD_VEL_TOPIC = "/cmd_vel"


def has_trace_topic(path: str | os.PathLike[str]) -> bool:
    """Whether the bag at ``path`` has a :data:`TRACE_TOPIC` message (reads up to the first)."""
    return next(iter(iter_bag(Path(path), {TRACE_TOPIC})), None) is not None


def topics_run(path: str | os.PathLike[str], *, target_topic: Topic, velocity_topic: Topic,
               controller: Loc = "SWNODE", robot: Loc = "MOVABLEBASE",
               goal_topics: Sequence[str] = GOAL_TOPICS, cmd_vel: str = CMD_VEL_TOPIC,
               odom_topic: str = ODOM_TOPIC, resolution: int = 10**6) -> RecordedRun:
    """A run rebuilt from a bag's ROS topics alone (``rosbag record``, ``ros2 bag record``; no
    :data:`TRACE_TOPIC`), reading only ``goal_topics``, ``cmd_vel`` and ``odom_topic``:

    * each goal that converts (``PoseStamped``, frame map/odom, finite) is a receive of
      ``target_topic`` at ``controller``, at its recording time;
    * each ``Twist`` on ``cmd_vel`` that differs from the one before it (the first from zero, the
      robot's initial velocity) is a receive of ``velocity_topic`` at ``robot``: a keep-alive
      driver repeats the command in force, and repeats are not new commands;
    * odometry at its header stamp, as :func:`bag_run` reads it.

    Times are seconds from the first message read. There are no send events and no cause links:
    the checks that need them (handler outputs, send timing, delivery delays) need the trace."""
    from roscert.geometry import Polar2D
    from roscert.ros._convert import pose_stamped_cart2d, twist_polar2d

    goal_c, twist_c, odom_c = (pose_stamped_cart2d(resolution), twist_polar2d(resolution),
                               odometry_sample())
    events: list[Event] = []
    index: dict[Loc, int] = {}
    odom: list[OdomRecord] = []
    epoch: int | None = None
    last_cmd: Any = Polar2D(Fraction(0), Fraction(0))
    skipped = 0

    def receive(loc: Loc, t: Fraction, topic: Topic, payload: Any) -> None:
        i = index.get(loc, 0)
        index[loc] = i + 1
        events.append(Event(loc, i, t, EventKind.RECEIVE, mk_imm_mesg(topic, payload)))

    for m in iter_bag(Path(path), {*goal_topics, cmd_vel, odom_topic}):
        if epoch is None:
            epoch = m.time_ns
        t = Fraction(max(m.time_ns - epoch, 0), NS_PER_S)
        try:
            if m.ros_name == odom_topic:
                s = odom_c.from_ros(m.data)
                if s.stamp_ns >= epoch:
                    odom.append((Fraction(s.stamp_ns - epoch, NS_PER_S), s))
            elif m.ros_name == cmd_vel:
                cmd = twist_c.from_ros(m.data)
                if cmd != last_cmd:
                    receive(robot, t, velocity_topic, cmd)
                    last_cmd = cmd
            else:
                receive(controller, t, target_topic, goal_c.from_ros(m.data))
        except (InputError, KeyError, TypeError) as exc:
            if m.ros_name == odom_topic:
                raise InputError(f"{path}: {odom_topic} message is malformed ({exc})",
                                 field=odom_topic, allowed="nav_msgs/Odometry") from None
            skipped += 1  # a goal the runner would have rejected, a non-planar Twist
    odom.sort(key=lambda r: r[0])
    note = f"; {skipped} message(s) that do not convert skipped" if skipped else ""
    return RecordedRun(Trace(events), tuple(odom),
                       f"bag {path} (topics {', '.join((*goal_topics, cmd_vel, odom_topic))}; "
                       f"no {TRACE_TOPIC}{note})", trace_topic=False)


def _header(text: str, name: str) -> dict[str, Any]:
    try:
        head = json.loads(text)
    except ValueError:
        head = None
    if (not isinstance(head, dict) or head.get("format") != _TRACE_FORMAT
            or head.get("version") != _TRACE_VERSION):
        raise InputError(f"{name}: the first {TRACE_TOPIC} message is not a trace header",
                         field=TRACE_TOPIC, allowed=f'{{"format": "{_TRACE_FORMAT}", "version": '
                                                    f'{_TRACE_VERSION}, "epoch_wall_ns": N}}')
    epoch = head.get("epoch_wall_ns")
    if isinstance(epoch, bool) or not isinstance(epoch, int) or epoch < 0:
        raise InputError(f"{name}: epoch_wall_ns = {epoch!r}", field="epoch_wall_ns",
                         allowed="integer >= 0 (nanoseconds)")
    return head


def odometry_path(trace_path: str | os.PathLike[str]) -> Path:
    """Where the odometry of the trace file ``trace_path`` is kept: ``run.jsonl`` →
    ``run.odom.jsonl`` (any other name gets ``.odom.jsonl`` appended)."""
    p = Path(trace_path)
    stem = p.name[: -len(".jsonl")] if p.name.endswith(".jsonl") else p.name
    return p.with_name(stem + ".odom.jsonl")


_ODOM_KEYS = ("time", "x", "y", "theta", "v", "omega")
_ODOM_HEADER = json.dumps({"format": _ODOM_FORMAT, "version": _ODOM_VERSION},
                          separators=(",", ":")) + "\n"


def odometry_to_json(record: OdomRecord) -> dict[str, Any]:
    """The JSON object of one odometry line (module notes) for ``(t, sample)``."""
    t, s = record
    vals = (t, s.x, s.y, s.theta, s.v, s.omega)
    obj: dict[str, Any] = {k: encode_rational(v) for k, v in zip(_ODOM_KEYS, vals, strict=True)}
    obj["stamp_ns"] = s.stamp_ns
    return obj


def write_odometry_jsonl(odometry: Iterable[OdomRecord], path: str | os.PathLike[str]) -> int:
    """Write odometry samples ``(t, sample)`` as JSON Lines (module notes), atomically; returns
    the count."""
    dumps = json.JSONEncoder(separators=(",", ":")).encode
    n = 0
    with atomic_writer(path) as f:
        f.write(_ODOM_HEADER)
        for rec in odometry:
            f.write(dumps(odometry_to_json(rec)) + "\n")
            n += 1
    return n


class OdometryWriter(JsonlAppender):
    """Append odometry samples to an odometry file as they arrive, crash-safely: the file format
    of :func:`write_odometry_jsonl`, written like a live trace (:class:`~roscert.loe.
    JsonlTraceWriter`: one flushed line per sample by default, a torn tail cut off on resume;
    ``replace`` starts an existing file afresh, ``background`` writes on the writer's own
    thread). Read it back with :func:`read_odometry_jsonl`, or after a crash with
    :func:`recover_odometry_jsonl`."""

    def __init__(self, path: str | os.PathLike[str], *, flush_every: int = 1,
                 fsync_every: int | None = None, replace: bool = False,
                 background: bool = False) -> None:
        super().__init__(path, header_line=_ODOM_HEADER, encode=odometry_to_json,
                         recover=recover_odometry_jsonl, flush_every=flush_every,
                         fsync_every=fsync_every, replace=replace, background=background)

    def on_sample(self, t: Fraction, sample: OdomSample) -> None:
        """Append the sample received at event time ``t`` (seconds)."""
        self.append((t, sample))


@dataclass(frozen=True)
class RecoveredOdometry:
    """What :func:`recover_odometry_jsonl` found: the ``odometry`` of every complete line (file
    order), their number ``samples``, ``complete_bytes`` (the file's length up to its last
    complete line) and ``torn_bytes`` (a final line cut short by a crash; 0 if none)."""

    odometry: tuple[OdomRecord, ...]
    samples: int
    complete_bytes: int
    torn_bytes: int


def recover_odometry_jsonl(path: str | os.PathLike[str]) -> RecoveredOdometry:
    """Read an odometry file that may have been cut short by a crash: every complete line is
    parsed as strictly as :func:`read_odometry_jsonl` does; only an unterminated last line is set
    aside (:attr:`RecoveredOdometry.torn_bytes`)."""
    data, torn = complete_lines(path, _ODOM_HEADER, "odometry")
    if not data:
        return RecoveredOdometry((), 0, 0, torn)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 (byte {exc.start})", field="odometry",
                         allowed="an odometry file (roscert run --trace)") from None
    recs = tuple(_odom_lines(text.splitlines(), str(Path(path))))
    return RecoveredOdometry(recs, len(recs), len(data), torn)


def read_odometry_jsonl(path: str | os.PathLike[str]) -> list[OdomRecord]:
    """Read an odometry file written by :func:`write_odometry_jsonl` (time order is restored);
    a malformed line is an :class:`InputError` naming the line and the field."""
    p = Path(path)
    text = read_input_text(p, field="odometry",
                           allowed="a readable odometry file (roscert run --trace)")
    return sorted(_odom_lines(text.splitlines(), str(p)), key=lambda r: r[0])


def _odom_lines(lines: Sequence[str], name: str) -> Iterator[OdomRecord]:
    allowed = f'line 1 {{"format": "{_ODOM_FORMAT}", "version": {_ODOM_VERSION}}}'
    try:
        head = json.loads(lines[0]) if lines else None
    except ValueError:
        head = None
    if not isinstance(head, dict) or head.get("format") != _ODOM_FORMAT \
            or head.get("version") != _ODOM_VERSION:
        raise InputError(f"{name}: line 1 is not an odometry header", field="line 1",
                         allowed=allowed)
    keys = {*_ODOM_KEYS, "stamp_ns"}
    for lineno, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except ValueError:
            obj = None
        if not isinstance(obj, dict) or set(obj) != keys:
            raise InputError(f"{name}: line {lineno} is not an odometry sample",
                             field=f"line {lineno}", allowed="an object with keys "
                                                             + ", ".join(sorted(keys)))
        stamp = obj["stamp_ns"]
        if isinstance(stamp, bool) or not isinstance(stamp, int):
            raise InputError(f"{name}: line {lineno}: stamp_ns = {stamp!r}",
                             field=f"line {lineno}: stamp_ns", allowed="integer (nanoseconds)")
        try:
            t, x, y, th, v, w = (decode_rational(obj[k], k) for k in _ODOM_KEYS)
        except InputError as err:
            raise InputError(f"{name}: line {lineno}: {err}", field=f"line {lineno}: {err.field}",
                             allowed=err.allowed) from None
        if t < 0:
            raise InputError(f"{name}: line {lineno}: time {t} < 0",
                             field=f"line {lineno}: time", allowed="seconds >= 0")
        yield t, OdomSample(x, y, th, v, w, stamp)


def _is_bag(p: Path) -> bool:
    return p.is_dir() or p.name.endswith((".bag", ".mcap"))


def read_run(path: str | os.PathLike[str], *, odometry: str | os.PathLike[str] | None = None
             ) -> RecordedRun:
    """The run recorded at ``path``: a bag (``.bag``, ``.mcap``, or a rosbag2 directory;
    :func:`bag_run`) or a roscert JSON Lines trace, whose odometry is read from ``odometry`` or,
    when that is not given, from :func:`odometry_path` if that file exists (else none)."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p} does not exist", field="file",
                         allowed="a trace (.jsonl) or a bag (.bag, .mcap, rosbag2 directory)")
    if _is_bag(p):
        if odometry is not None:
            raise InputError("a bag carries its own odometry", field="--odometry",
                             allowed="only with a JSON Lines trace")
        return bag_run(p)
    trace = read_jsonl(p)
    op = Path(odometry) if odometry is not None else odometry_path(p)
    if odometry is not None and not op.exists():
        raise InputError(f"{op} does not exist", field="--odometry",
                         allowed="an odometry file written by roscert run --trace")
    odom = read_odometry_jsonl(op) if op.exists() else []
    return RecordedRun(trace, tuple(odom), f"trace {p}" + (f" + odometry {op}" if odom else ""))
