"""Transport-agnostic node runner: run a roscert ``SoftwareAgent`` on a message bus.

This is the Python counterpart of the ROSCoq shims (spec §4.6 ``runSwNode``, §4.7 ``ROSCoqShim``):
subscribe to every topic the agent reads, turn each incoming ROS message into a roscert
:class:`~roscert.loe.Message` (delay 0), run the handler with its state threaded between messages,
and publish each output after its requested delay. Two back ends plug in through :class:`Transport`:
ROS 1 (:mod:`roscert.ros._ros1`, rospy against a real ``roscore``) and the ROS 2 wire over Cyclone
DDS (``roscert.ros._dds``).

Delay semantics (the Coq ``SwSemantics`` of spec §1.6, **not** the Haskell shim's chained delays):
a receive dequeued at ``t_recv`` whose handler returns ``[m_0, …, m_{k−1}]`` sends ``m_i`` at

    t_recv + procTime + Σ_{j≤i} delay(m_j)

(cumulative from the end of the assumed processing time; errors do not accumulate). The due time is
computed exactly in rationals and rounded once to the nearest nanosecond of the monotonic clock. If the
handler itself takes longer than ``procTime`` the sends go out as soon as possible (late) and a runtime
monitor (:mod:`roscert.ros._monitor`) reports the broken ``timingAcc`` assumption.

Receives are *dequeues* (ROSCoq ``deqEvt``): incoming messages wait in a FIFO inbox and the next one is
dequeued only after every send of the previous block has gone out, because ``SwSemantics`` admits no
receive while outputs are pending. Queueing time therefore counts as delivery delay, as the spec says it
must.

Every receive and send is recorded by a :class:`TraceRecorder` as a :class:`~roscert.loe.Event` with an
exact rational time (``Fraction(ns − epoch_ns, 10⁹)`` seconds of ``CLOCK_MONOTONIC``). Cause links:

* a send's ``cause`` is its triggering receive (always known);
* a receive's ``cause`` is the send that delivered it when that send was recorded by the *same*
  recorder: sends are keyed by (publisher identity, ROS topic, per-publisher sequence number) and a
  receive carries (publisher identity, ROS topic, per-connection arrival count) from its transport.
  This relies on the link being FIFO and loss-free from the publisher's first message (TCPROS is FIFO
  per connection; queues are sized so nothing is dropped; runners wait for their subscribers before the
  first send). Messages from outside peers (``rostopic pub``, RViz) have no recorded send: their receive
  has ``cause = None`` and :meth:`TraceRecorder.receive_info` keeps the sender's name.
"""

from __future__ import annotations

import ctypes
import gc
import heapq
import itertools
import logging
import os
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Generic, Protocol, TypeVar, cast

from roscert.agents import SoftwareAgent
from roscert.errors import InputError, SpecError
from roscert.loe import Event, EventKind, EventRef, Loc, Message, Topic, Trace, mk_imm_mesg

_log = logging.getLogger("roscert.ros")

S = TypeVar("S")

NS_PER_S = 1_000_000_000

RosData = Mapping[str, Any]
"""A ROS message as transport-neutral plain data: a dict from field name to ``float``/``int``/``str``,
a nested dict, or a list, with the field names of the ROS message definition. Header stamps are
``{"sec": int, "nanosec": int}`` (ROS 2 names; the ROS 1 transport maps ``secs``/``nsecs``)."""


@dataclass(frozen=True)
class TopicBinding:
    """One row of the topic table (spec §4.6 ``RosHaskImplementable``): the roscert ``topic``, the
    ROS topic name ``ros_name`` (e.g. ``"/icreate_vel"``), the ROS type ``ros_type`` in ROS 1 spelling
    (``"geometry_msgs/Vector3"``; the DDS back end maps it to ``geometry_msgs::msg::dds_::Vector3_``),
    and the conversions ``to_ros`` (payload → :data:`RosData`) and ``from_ros`` (:data:`RosData` →
    payload), ROSCoq's ``toImpl``/``fromImpl``."""

    topic: Topic
    ros_name: str
    ros_type: str
    to_ros: Callable[[Any], dict[str, Any]]
    from_ros: Callable[[RosData], Any]

    def __post_init__(self) -> None:
        if not self.ros_name.startswith("/"):
            raise InputError(f"ros_name must be an absolute ROS name, got {self.ros_name!r}",
                             field="ros_name", allowed="a name starting with '/'")
        if self.ros_type.count("/") != 1:
            raise InputError(f"ros_type must be 'package/Type', got {self.ros_type!r}",
                             field="ros_type", allowed="e.g. 'geometry_msgs/Twist'")


@dataclass(frozen=True, slots=True)
class ReceiveInfo:
    """What a transport knows about one delivered message: ``sender`` (the publisher's identity, e.g.
    the ROS 1 caller id; ``None`` if unknown), ``seq`` (the 0-based arrival count on this connection,
    which equals the publisher's sequence number on a FIFO loss-free link; ``None`` if unknown) and
    ``arrival_ns`` (monotonic clock reading in the transport's callback)."""

    sender: str | None
    seq: int | None
    arrival_ns: int


class Transport(Protocol):
    """A message bus a :class:`NodeRunner` runs on (ROS 1, the ROS 2 DDS wire, …).

    * ``now_ns()`` — the monotonic clock in nanoseconds (``time.monotonic_ns``, i.e.
      ``CLOCK_MONOTONIC``, which is shared by all processes on one Linux machine);
    * ``identity`` — the publisher identity receivers see as :attr:`ReceiveInfo.sender`;
    * ``advertise(b)`` — declare a publisher for ``b.ros_name`` with type ``b.ros_type``;
    * ``publish(b, data)`` — send one message; returns the per-(identity, topic) sequence number it had
      (0, 1, 2, … in publish order);
    * ``subscribe(b, callback)`` — deliver each message on ``b.ros_name`` as ``callback(data, info)``
      (from any thread);
    * ``wait_for_subscribers(b, count, timeout)`` — block until ``count`` subscribers are connected to
      our publisher of ``b``; returns whether they are;
    * ``close()`` — release everything; idempotent.
    """

    identity: str

    def now_ns(self) -> int: ...

    def advertise(self, binding: TopicBinding) -> None: ...

    def publish(self, binding: TopicBinding, data: dict[str, Any]) -> int: ...

    def subscribe(self, binding: TopicBinding,
                  callback: Callable[[RosData, ReceiveInfo], None]) -> None: ...

    def wait_for_subscribers(self, binding: TopicBinding, count: int, timeout: float) -> bool: ...

    def close(self) -> None: ...


class PreparingTransport(Transport, Protocol):
    """A :class:`Transport` that can build the wire message ahead of time:
    ``prepare(b, data)`` converts :data:`RosData` to the transport's native message (validating
    it) and ``publish_prepared(b, prepared)`` sends it, returning the sequence number as
    ``publish`` does. ``publish(b, data)`` must equal ``publish_prepared(b, prepare(b, data))``.
    The :class:`NodeRunner` prepares each delayed send when it is scheduled, so that only the
    hand-over to the wire happens at the due time."""

    def prepare(self, binding: TopicBinding, data: dict[str, Any]) -> Any: ...

    def publish_prepared(self, binding: TopicBinding, prepared: Any) -> int: ...


# ---------------------------------------------------------------------------------------------
# Clock and recorder


@dataclass(frozen=True, slots=True)
class Clock:
    """Event time base: ``to_time(ns)`` is the exact rational ``(ns − epoch_ns) / 10⁹`` seconds of
    the monotonic clock ``now_ns``. All runners of one run share one ``Clock`` so their events are on
    one time axis (ROSCoq's global ``eTime``)."""

    now_ns: Callable[[], int] = time.monotonic_ns
    epoch_ns: int = field(default_factory=time.monotonic_ns)

    def to_time(self, ns: int) -> Fraction:
        if ns < self.epoch_ns:
            raise InputError(f"clock reading {ns} ns precedes the epoch {self.epoch_ns} ns",
                             field="ns", allowed=f">= {self.epoch_ns}")
        return Fraction(ns - self.epoch_ns, NS_PER_S)

    def to_ns(self, t: Fraction) -> int:
        """The monotonic reading of event time ``t`` (seconds), rounded to the nearest nanosecond."""
        return self.epoch_ns + round(t * NS_PER_S)


@dataclass(frozen=True, slots=True)
class SendKey:
    """Identifies one publication on the wire: publisher identity, ROS topic, sequence number."""

    sender: str
    ros_name: str
    seq: int


@dataclass(frozen=True, slots=True)
class RecordedReceive:
    """Side information of a recorded receive: the wire key it arrived with (``None`` parts when the
    transport could not tell), when it arrived (before queueing) and the ROS topic."""

    sender: str | None
    ros_name: str
    seq: int | None
    arrival: Fraction


class TraceRecorder:
    """Thread-safe builder of one run's :class:`~roscert.loe.Trace`.

    Indices are assigned per location in recording order. Listeners (e.g. the runtime monitor) are
    called synchronously with every new event as ``fn(event, key)``, where ``key`` is the send's
    wire key, or the key a receive arrived with (``None`` if the transport could not tell); they
    must be quick. A receive can be recorded a few microseconds *before* the send that delivered it
    (the receiving thread may run before the publishing thread records), so its ``cause`` may still
    be ``None`` when listeners see it: they match keys themselves, and :meth:`trace` links it.
    *Linked* listeners (``add_listener(fn, linked=True)``, e.g. a crash-safe trace writer) get each
    event once its ``cause`` is final instead: such a receive — one carrying a wire key of a
    publication :meth:`expect_sends` announced — is held back until its send is recorded (then
    handed over linked, right after the send), or until ``horizon`` seconds of event time have
    passed, or :meth:`release_held` is called (then as it is).

    ``retain=True`` (the default) keeps every event in memory for :meth:`events` and
    :meth:`trace`. ``retain=False`` is for long live runs whose events go to disk through a linked
    listener: memory stays bounded — only the wire keys and arrival times of the last ``horizon``
    seconds are kept, for linking and :meth:`receive_info` — and :meth:`events`/:meth:`trace`
    read the stored events back through ``replay()`` (e.g. from the trace file), plus the held
    ones. A receive arriving more than ``horizon`` seconds after its send is then not linked.
    """

    def __init__(self, clock: Clock | None = None, *, retain: bool = True,
                 horizon: Fraction | int = 10,
                 replay: Callable[[], Iterable[Event]] | None = None) -> None:
        if isinstance(horizon, bool) or not isinstance(horizon, (int, Fraction)) or horizon <= 0:
            raise InputError(f"horizon must be a rational > 0, got {horizon!r}", field="horizon",
                             allowed="seconds > 0 (exact rational)")
        self.clock = clock or Clock()
        self.retain = retain
        self.horizon = Fraction(horizon)
        self._replay = replay
        self._lock = threading.Lock()
        self._events: list[Event] = []
        self._next_index: dict[Loc, int] = {}
        self._sends: dict[SendKey, EventRef] = {}
        self._receives: dict[EventRef, RecordedReceive] = {}
        self._window: deque[tuple[Fraction, SendKey | None, EventRef | None]] = deque()
        self._expected: set[tuple[str, str]] = set()
        # held receives in recording order, and which of them each wire key has (a duplicate
        # delivery can hold two receives of one key before its send is recorded)
        self._held: dict[EventRef, tuple[Event, SendKey]] = {}
        self._held_keys: dict[SendKey, list[EventRef]] = {}
        self._listeners: list[Callable[[Event, SendKey | None], None]] = []
        self._linked: list[Callable[[Event, SendKey | None], None]] = []
        self._latest = Fraction(0)
        self.recorded = 0

    def add_listener(self, fn: Callable[[Event, SendKey | None], None], *,
                     linked: bool = False) -> None:
        """Call ``fn(event, key)`` for every event recorded from now on: at once, or with
        ``linked`` once its cause is final (class docstring)."""
        with self._lock:
            (self._linked if linked else self._listeners).append(fn)

    def expect_sends(self, sender: str, ros_name: str) -> None:
        """Announce that sends of ``sender`` on ``ros_name`` will be recorded here (a
        :class:`NodeRunner` does so for each topic it publishes), so a receive of one recorded
        before its send is held back from linked listeners until the send is known."""
        with self._lock:
            self._expected.add((sender, ros_name))

    def record_receive(self, loc: Loc, ns: int, message: Message, *, ros_name: str,
                       info: ReceiveInfo) -> Event:
        """Record a receive (``deqEvt``) at monotonic time ``ns``; links its ``cause`` when the
        delivering send was recorded here."""
        t = self.clock.to_time(ns)
        arrival = self.clock.to_time(max(info.arrival_ns, self.clock.epoch_ns))
        key = (SendKey(info.sender, ros_name, info.seq)
               if info.sender is not None and info.seq is not None else None)
        with self._lock:
            cause = self._sends.get(key) if key is not None else None
            idx = self._next_index.get(loc, 0)
            self._next_index[loc] = idx + 1
            ev = Event(loc, idx, t, EventKind.RECEIVE, message, None, cause)
            self.recorded += 1
            if self.retain:
                self._events.append(ev)
            self._receives[ev.ref] = RecordedReceive(info.sender, ros_name, info.seq, arrival)
            held = (cause is None and key is not None
                    and (key.sender, key.ros_name) in self._expected)
            if held:
                assert key is not None
                self._held[ev.ref] = (ev, key)
                self._held_keys.setdefault(key, []).append(ev.ref)
            if not self.retain:
                self._window.append((t, None, ev.ref))
            released = self._advance(t)
            listeners, linked = tuple(self._listeners), tuple(self._linked)
        for fn in listeners:
            fn(ev, key)
        if linked:
            out = released if held else [*released, (ev, key)]
            for e, k in out:
                for fn in linked:
                    fn(e, k)
        return ev

    def record_send(self, loc: Loc, ns: int, message: Message, *, start_index: int,
                    cause: EventRef | None, key: SendKey | None) -> Event:
        """Record a send (``sendEvt``) at monotonic time ``ns`` with its position ``start_index`` in
        the handler's output block and its triggering receive ``cause``; ``key`` is how receivers
        will identify it on the wire."""
        t = self.clock.to_time(ns)
        with self._lock:
            idx = self._next_index.get(loc, 0)
            self._next_index[loc] = idx + 1
            ev = Event(loc, idx, t, EventKind.SEND, message, start_index, cause)
            self.recorded += 1
            if self.retain:
                self._events.append(ev)
            out: list[tuple[Event, SendKey | None]] = [(ev, key)]
            if key is not None:
                self._sends[key] = ev.ref
                self._expected.add((key.sender, key.ros_name))
                for ref in self._held_keys.pop(key, ()):  # receives that raced ahead: linked
                    early, _ = self._held.pop(ref)
                    out.append((_with_cause(early, ev.ref), key))
            if not self.retain:
                self._window.append((t, key, None))
            out[:0] = self._advance(t)
            listeners, linked = tuple(self._listeners), tuple(self._linked)
        for fn in listeners:
            fn(ev, key)
        for e, k in out:
            for fn in linked:
                fn(e, k)
        return ev

    def _advance(self, t: Fraction) -> list[tuple[Event, SendKey | None]]:
        """(Lock held.) Forget what is older than the horizon; return held receives to release."""
        self._latest = max(self._latest, t)
        limit = self._latest - self.horizon
        if not self.retain:
            w = self._window
            while w and w[0][0] < limit:
                _, key, ref = w.popleft()
                if key is not None:
                    self._sends.pop(key, None)
                elif ref is not None:
                    self._receives.pop(ref, None)
        return self._release(limit)

    def _release(self, limit: Fraction | None) -> list[tuple[Event, SendKey | None]]:
        out: list[tuple[Event, SendKey | None]] = []
        held = self._held
        while held:
            ref = next(iter(held))
            ev, key = held[ref]
            if limit is not None and ev.time >= limit:
                break
            del held[ref]
            refs = self._held_keys[key]
            refs.remove(ref)
            if not refs:
                del self._held_keys[key]
            out.append((ev, key))
        return out

    def release_held(self, now: Fraction | None = None) -> None:
        """Hand held receives over to linked listeners as they are (unlinked): those recorded
        more than ``horizon`` before event time ``now`` (seconds; what else is older is forgotten
        too), or all of them (``None``; at the end of a run)."""
        with self._lock:
            out = self._release(None) if now is None else self._advance(now)
            linked = tuple(self._linked)
        for e, k in out:
            for fn in linked:
                fn(e, k)

    def receive_info(self, ref: EventRef) -> RecordedReceive | None:
        """Wire information about the receive ``ref`` (sender name, topic, sequence, arrival);
        with ``retain=False`` only for receives of the last ``horizon`` seconds."""
        with self._lock:
            return self._receives.get(ref)

    def send_ref(self, key: SendKey) -> EventRef | None:
        """The recorded send with wire key ``key``, if any (with ``retain=False``: of the last
        ``horizon`` seconds)."""
        with self._lock:
            return self._sends.get(key)

    @property
    def event_count(self) -> int:
        """How many events were recorded so far (all locations)."""
        with self._lock:
            return sum(self._next_index.values())

    def retained(self) -> int:
        """How many objects the recorder holds now (events, wire keys, arrival records, held
        receives): constant in the run's length with ``retain=False``."""
        with self._lock:
            return (len(self._events) + len(self._sends) + len(self._receives)
                    + len(self._window) + len(self._held) + len(self._held_keys))

    def events(self) -> list[Event]:
        """The events recorded so far (recording order; with ``retain=False``: those ``replay``
        gives back, then the held receives)."""
        if self.retain:
            with self._lock:
                return list(self._events)
        if self._replay is None:
            raise SpecError("this recorder keeps no events (retain=False) and has no replay",
                            field="retain", allowed="retain=True, or a replay function")
        stored = list(self._replay())
        with self._lock:
            return [*stored, *(ev for ev, _ in self._held.values())]

    def trace(self) -> Trace:
        """The run so far as a :class:`~roscert.loe.Trace`. Receives whose send was recorded
        *after* them (a race between threads of one process) are linked here."""
        events = self.events()
        with self._lock:
            out: list[Event] = []
            for ev in events:
                if ev.is_receive and ev.cause is None:
                    info = self._receives.get(ev.ref)
                    if info is not None and info.sender is not None and info.seq is not None:
                        ref = self._sends.get(SendKey(info.sender, info.ros_name, info.seq))
                        if ref is not None:
                            ev = _with_cause(ev, ref)
                out.append(ev)
        return Trace(out)


def _with_cause(ev: Event, cause: EventRef) -> Event:
    return Event(ev.loc, ev.index, ev.time, ev.kind, ev.message, ev.start_index, cause)


# ---------------------------------------------------------------------------------------------
# Scheduler


RT_PRIORITY = 10
"""``SCHED_FIFO`` priority of a realtime :class:`Scheduler` thread: above every normal
(``SCHED_OTHER``) thread, below the kernel's interrupt threads (priority 50)."""

_WINDOW = 256  # wake-up lateness samples kept for the adaptive margin
_MARGIN_FLOOR_NS = 50_000  # the margin never goes below this (ns)
_TAIL_NS = 30_000  # the last stretch of stage 2 is a busy-wait (ns)


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


def _load_nanosleep() -> Callable[[Any, Any], int] | None:
    # ctypes.PyDLL does *not* release the GIL around the call (ctypes.CDLL would)
    try:
        fn = ctypes.PyDLL(None).nanosleep
    except (OSError, AttributeError):  # pragma: no cover - not POSIX
        return None
    fn.argtypes = [ctypes.POINTER(_Timespec), ctypes.c_void_p]
    fn.restype = ctypes.c_int
    return cast(Callable[[Any, Any], int], fn)


_NANOSLEEP = _load_nanosleep()


def sleep_holding_gil(ns: int) -> None:
    """Sleep at least ``ns`` nanoseconds (fewer if a signal interrupts) *without* releasing the
    GIL: no other Python thread of the process runs meanwhile, so none can be holding the GIL when
    the caller wakes. Busy-waits (also holding the GIL) where ``nanosleep`` is unavailable."""
    if ns <= 0:
        return
    if _NANOSLEEP is None:  # pragma: no cover - not POSIX
        end = time.monotonic_ns() + ns
        while time.monotonic_ns() < end:
            pass
        return
    ts = _Timespec(ns // NS_PER_S, ns % NS_PER_S)
    _NANOSLEEP(ctypes.byref(ts), None)


def _precise_timer_slack() -> None:
    """Set the calling thread's timer slack to 1 ns (Linux ``PR_SET_TIMERSLACK``; the default
    50 µs lets the kernel defer a timed wake-up by that much). No privileges needed."""
    if not sys.platform.startswith("linux"):  # pragma: no cover - Linux only
        return
    try:
        ctypes.CDLL(None).prctl(29, 1, 0, 0, 0)  # 29 = PR_SET_TIMERSLACK
    except (OSError, AttributeError):  # pragma: no cover - no prctl
        pass


def _enter_realtime() -> str:
    """Make the calling *thread* ``SCHED_FIFO`` at :data:`RT_PRIORITY` (on Linux ``pid 0`` is
    the calling thread). Needs ``CAP_SYS_NICE`` (e.g. root) or an ``RLIMIT_RTPRIO`` ≥ the
    priority; without it the thread stays ``SCHED_OTHER``. Returns the policy in force."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(RT_PRIORITY))
    except (AttributeError, OSError) as exc:  # PermissionError without privileges
        _log.info("scheduler thread stays SCHED_OTHER (SCHED_FIFO refused: %s)", exc)
        return "SCHED_OTHER"
    return "SCHED_FIFO"


def tune_for_timing(switch_interval: float = 0.0005, freeze_gc: bool = True) -> None:
    """Process-wide interpreter settings that shorten the tail of delayed sends; call once after
    start-up (nodes, transports and subscriptions created). Both are global to the process, so
    the library never applies them on its own; ``roscert run`` does, after set-up (``--no-tune``
    skips it):

    * ``sys.setswitchinterval(switch_interval)`` (seconds; Python's default is 5 ms): a thread
      waiting for the GIL forces a hand-over after this long, so a scheduler thread that wakes
      while rospy's or DDS's receive threads keep re-taking the GIL waits at most about this long
      (the :class:`Scheduler`'s adaptive margin then covers the wait);
    * ``gc.freeze()`` after a full collection (when ``freeze_gc``): objects alive at start-up
      (rospy, Cyclone, numpy, the program) move to a permanent generation, so a later full
      collection — which holds the GIL — scans only what the run allocated (measured here: the
      longest pause falls from 25–55 ms to about 3 ms).

    Measured effects: ``docs/ros-mapping.md``, timing section."""
    if not 0 < switch_interval <= 1:
        raise InputError(f"switch_interval must be in (0, 1] s, got {switch_interval!r}",
                         field="switch_interval", allowed="seconds in (0, 1], e.g. 0.0005")
    sys.setswitchinterval(switch_interval)
    if freeze_gc:
        gc.collect()
        gc.freeze()


class _Task:
    __slots__ = ("due_ns", "fn", "cancelled")

    def __init__(self, due_ns: int, fn: Callable[[int], None]) -> None:
        self.due_ns = due_ns
        self.fn = fn
        self.cancelled = False

    def cancel(self) -> None:
        self.cancelled = True


class Scheduler:
    """One thread running callbacks at monotonic due times (a heap keyed by due time, ties in
    submission order). Each callback receives the clock reading at which it started
    (``fn(now_ns)``); callbacks run one at a time; an exception in one is logged and reported to
    ``on_error``.

    Waiting for a due time has two stages (measured causes and figures: ``docs/ros-mapping.md``,
    timing section):

    1. sleep on a condition variable (GIL released; woken early when an earlier task arrives)
       until ``due − margin``;
    2. sleep the rest *holding the GIL* (:func:`sleep_holding_gil`), so that at the due instant no
       other Python thread of the process (rospy's or DDS's receive threads, other schedulers) can
       be holding it — waiting for the GIL otherwise costs up to the interpreter's 5 ms switch
       interval — and busy-wait the last 30 µs (a timed wake-up overshoots by about 10 µs).
       Other Python threads are paused for at most ``margin`` per task.

    ``margin`` adapts: the p99 of the last 256 measured stage-1 wake-up latenesses plus 50 µs,
    capped at ``spin_ns`` (and starting there); ``spin_ns = 0`` disables stage 2 (a plain sleep,
    for tasks whose timing is not judged). Apart from that 30 µs tail nothing spins: the thread uses
    no CPU while it waits.

    ``realtime=True`` asks for ``SCHED_FIFO`` (:data:`RT_PRIORITY`) for this thread only: the OS
    then wakes it within tens of µs even when every core is busy, which no in-process measure can
    achieve under ``SCHED_OTHER``. It needs ``CAP_SYS_NICE`` (root) or ``RLIMIT_RTPRIO``; without
    it the thread stays ``SCHED_OTHER`` (logged at INFO; :attr:`policy` says which). The thread's
    timer slack is set to 1 ns either way (Linux).
    """

    def __init__(self, now_ns: Callable[[], int] = time.monotonic_ns, *,
                 spin_ns: int = 2_000_000, realtime: bool = False,
                 name: str = "roscert-scheduler",
                 on_error: Callable[[BaseException], None] | None = None) -> None:
        if spin_ns < 0:
            raise InputError(f"spin_ns must be >= 0, got {spin_ns}", field="spin_ns",
                             allowed="integer >= 0 (nanoseconds)")
        self.now_ns = now_ns
        self.spin_ns = spin_ns
        self._realtime = realtime
        self._on_error = on_error
        self._heap: list[tuple[int, int, _Task]] = []
        self._counter = itertools.count()
        self._cv = threading.Condition()
        self._stopped = False
        self._margin = spin_ns
        self._late: deque[int] = deque(maxlen=_WINDOW)
        self.policy = "SCHED_OTHER"
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()
        self._ready.wait()

    def call_at(self, due_ns: int, fn: Callable[[int], None]) -> _Task:
        """Run ``fn(now)`` at monotonic time ``due_ns`` (immediately if it has passed)."""
        task = _Task(due_ns, fn)
        with self._cv:
            if self._stopped:
                raise SpecError("scheduler is stopped", field="scheduler", allowed="a running scheduler")
            heapq.heappush(self._heap, (due_ns, next(self._counter), task))
            self._cv.notify()
        return task

    def call_soon(self, fn: Callable[[int], None]) -> _Task:
        return self.call_at(self.now_ns(), fn)

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the thread; pending tasks are dropped. Idempotent."""
        with self._cv:
            self._stopped = True
            self._cv.notify()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    @property
    def running(self) -> bool:
        return self._thread.is_alive() and not self._stopped

    @property
    def margin_ns(self) -> int:
        """The current stage-2 length (ns): how long before a due time the GIL is taken."""
        return self._margin

    def wake_lateness_ns(self) -> list[int]:
        """The recent stage-1 wake-up latenesses (ns, oldest first) the margin adapts to."""
        with self._cv:
            return list(self._late)

    def _adapt(self) -> None:
        if self.spin_ns == 0 or len(self._late) < 32:
            return
        s = sorted(self._late)
        p99 = s[(99 * (len(s) - 1)) // 100]
        self._margin = min(self.spin_ns, p99 + _MARGIN_FLOOR_NS)

    def _loop(self) -> None:
        if self._realtime:
            self.policy = _enter_realtime()
        _precise_timer_slack()
        self._ready.set()
        now_ns = self.now_ns
        while True:
            with self._cv:
                while True:
                    if self._stopped:
                        return
                    if not self._heap:
                        self._cv.wait()
                        continue
                    due = self._heap[0][0]
                    wake = due - self._margin
                    wait_ns = wake - now_ns()
                    if wait_ns <= 0:
                        break
                    if not self._cv.wait(wait_ns / NS_PER_S):  # timed out: a wake-up sample
                        self._late.append(now_ns() - wake)
                        if len(self._late) % 16 == 0:
                            self._adapt()
            # stage 2 outside the lock (holding the GIL nobody could take the lock anyway): sleep
            # to within _TAIL_NS of the due time, then spin the tail (a timed wake-up overshoots
            # by ~10 µs even under SCHED_FIFO)
            remaining = due - now_ns()
            while remaining > _TAIL_NS:
                sleep_holding_gil(remaining - _TAIL_NS)
                remaining = due - now_ns()
            while now_ns() < due:
                pass
            with self._cv:
                if self._stopped:
                    return
                # the earliest task: ours, or one submitted meanwhile with an earlier due time
                _, _, task = heapq.heappop(self._heap)
            if task.cancelled:
                continue
            try:
                task.fn(now_ns())
            except BaseException as exc:  # noqa: BLE001 — reported, the loop must survive
                _log.exception("scheduled task failed")
                if self._on_error is not None:
                    self._on_error(exc)


# ---------------------------------------------------------------------------------------------
# Node runner


@dataclass(frozen=True, slots=True)
class SendRecord:
    """One executed send, for timing figures (monotonic ns): ``requested_ns`` is the
    ``SwSemantics`` due time, ``actual_ns`` the instant the transport's publish call *began* (the
    message was already converted and built: the call does only serialisation and the hand-over
    to the wire) — the send event's time — and ``returned_ns`` the instant it returned."""

    requested_ns: int
    actual_ns: int
    event: Event
    returned_ns: int


class NodeRunner(Generic[S]):
    """Run a :class:`~roscert.agents.SoftwareAgent` (ROSCoq ``RosSwNode``) as node ``loc`` on a
    :class:`Transport`, with the semantics described in the module docstring.

    ``bindings`` maps every topic the agent subscribes to or publishes to its :class:`TopicBinding`
    (a missing one is a :class:`~roscert.errors.SpecError` naming the topic). ``recorder`` collects
    the events (a fresh one on the transport's clock if omitted). ``on_failure`` is called once, with
    the exception, when the handler or a conversion raises; the runner then stops processing (its
    pending sends are dropped) so that a driver adapter can stop the robot.

    Timing: the handler and the sends run on one :class:`Scheduler` thread; ``spin_ns`` caps its
    GIL-holding last stretch before each due time and ``realtime`` asks for ``SCHED_FIFO`` for that
    thread (kept ``SCHED_OTHER`` without privileges; see :class:`Scheduler`). Each output is
    converted and, on a :class:`PreparingTransport`, built into the wire message when its block is
    scheduled; a send is recorded at the instant its publish call begins (:class:`SendRecord`).

    Topics in ``external`` are not subscribed to: their owner checks each message and hands the
    admitted ones over with :meth:`inject` (e.g. a :class:`~roscert.ros.LiveLoop`'s goal gate).

    :attr:`sends` holds the :class:`SendRecord` of every send, or of the last ``sends_kept`` ones
    (a live run's memory must not grow with its length); :attr:`send_count` counts them all and
    :meth:`add_send_listener` sees each one.
    """

    def __init__(self, agent: SoftwareAgent[S], transport: Transport,
                 bindings: Sequence[TopicBinding], *, loc: Loc = "SWNODE",
                 recorder: TraceRecorder | None = None,
                 on_failure: Callable[[BaseException], None] | None = None,
                 spin_ns: int = 2_000_000, realtime: bool = True,
                 sends_kept: int | None = None, external: Iterable[Topic] = ()) -> None:
        by_topic = {b.topic: b for b in bindings}
        for t in (*agent.subscribes, *agent.publishes):
            if t not in by_topic:
                raise SpecError(f"no topic binding for {t.name!r}", field="bindings",
                                allowed=", ".join(b.topic.name for b in bindings) or "none given")
        self.agent = agent
        self.transport = transport
        self.loc = loc
        self.recorder = recorder or TraceRecorder(Clock(transport.now_ns))
        self._bindings = by_topic
        self._on_failure = on_failure
        self._state: S = agent.initial_state
        self._inbox: deque[tuple[Topic, RosData, ReceiveInfo]] = deque()
        self._inbox_lock = threading.Lock()
        self._busy = False
        self._pending = 0
        self._tasks: list[_Task] = []  # the scheduled sends of the block being processed
        self._failed: BaseException | None = None
        self._closed = False
        self._proc_ns = round(agent.proc_time * NS_PER_S)
        if sends_kept is not None and (isinstance(sends_kept, bool) or sends_kept < 0):
            raise InputError(f"sends_kept must be None or an integer >= 0, got {sends_kept!r}",
                             field="sends_kept", allowed="None (all) or integer >= 0")
        self.sends: deque[SendRecord] = deque(maxlen=sends_kept)
        self.send_count = 0
        self._send_listeners: list[Callable[[SendRecord], None]] = []
        # prepare-ahead when the transport supports it (see PreparingTransport)
        prep = getattr(transport, "prepare", None)
        pub = getattr(transport, "publish_prepared", None)
        if callable(prep) and callable(pub):
            self._prepare: Callable[[TopicBinding, dict[str, Any]], Any] = prep
            self._publish: Callable[[TopicBinding, Any], int] = pub
        else:
            self._prepare = lambda _b, data: data
            self._publish = transport.publish
        self.scheduler = Scheduler(transport.now_ns, spin_ns=spin_ns, realtime=realtime,
                                   name=f"roscert-runner-{loc}", on_error=self._fail)
        for t in agent.publishes:
            transport.advertise(by_topic[t])
            self.recorder.expect_sends(transport.identity, by_topic[t].ros_name)
        skip = frozenset(external)
        for t in agent.subscribes:
            if t not in skip:
                transport.subscribe(by_topic[t], self._make_callback(t))

    # -- public -------------------------------------------------------------------------------

    @property
    def state(self) -> S:
        """The handler state after the last processed message."""
        return self._state

    @property
    def failed(self) -> BaseException | None:
        """The exception that stopped the runner, if any."""
        return self._failed

    @property
    def idle(self) -> bool:
        """No message is queued or being processed and no send is pending."""
        with self._inbox_lock:
            return not self._busy and not self._inbox

    def wait_for_subscribers(self, topic: Topic, count: int = 1, timeout: float = 5.0) -> bool:
        """Block until ``count`` subscribers listen to our publisher of ``topic``."""
        return self.transport.wait_for_subscribers(self._bindings[topic], count, timeout)

    def wait_idle(self, timeout: float) -> bool:
        """Block until :attr:`idle` (or the timeout, seconds); returns whether idle."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.idle or self._failed is not None:
                return self.idle
            time.sleep(0.001)
        return self.idle

    def oldest_waiting_ns(self) -> int | None:
        """Arrival time (monotonic ns) of the oldest message still waiting in the inbox, or
        ``None``: how long it has waited is a lower bound on its delivery delay."""
        with self._inbox_lock:
            return self._inbox[0][2].arrival_ns if self._inbox else None

    def add_send_listener(self, fn: Callable[[SendRecord], None]) -> None:
        """Call ``fn(record)`` after every send, on the scheduler thread (keep it quick): for
        timing figures of runs longer than :attr:`sends` keeps."""
        self._send_listeners.append(fn)

    def inject(self, topic: Topic, data: RosData, info: ReceiveInfo) -> None:
        """Deliver a message as if it came from the transport (used by bag replay)."""
        self._enqueue(topic, data, info)

    def restart(self, topic: Topic, data: RosData, info: ReceiveInfo,
                before: Callable[[], None] | None = None) -> None:
        """Abandon the block being processed — its sends not yet made are dropped, the inbox
        is cleared and the handler state is reset to ``agent.initial_state`` — then call
        ``before()`` (e.g. stop the robot) and deliver the message as :meth:`inject` does. All
        of it runs on the scheduler thread, between two sends, so no send is half made."""
        def run(_now: int) -> None:
            with self._inbox_lock:
                self._inbox.clear()
                for task in self._tasks:
                    task.cancel()
                self._tasks.clear()
                self._pending = 0
                self._busy = False
                self._state = self.agent.initial_state
            if before is not None:
                before()
            self._enqueue(topic, data, info)

        if not self._closed and self._failed is None:
            self.scheduler.call_soon(run)

    def close(self) -> None:
        """Stop the scheduler; pending sends are dropped. Does not close the transport."""
        self._closed = True
        self.scheduler.stop()

    # -- internals ----------------------------------------------------------------------------

    def _make_callback(self, topic: Topic) -> Callable[[RosData, ReceiveInfo], None]:
        def callback(data: RosData, info: ReceiveInfo) -> None:
            self._enqueue(topic, data, info)
        return callback

    def _enqueue(self, topic: Topic, data: RosData, info: ReceiveInfo) -> None:
        if self._closed or self._failed is not None:
            return
        with self._inbox_lock:
            self._inbox.append((topic, data, info))
            start = not self._busy
            self._busy = True
        if start:
            self.scheduler.call_soon(self._process_next)

    def _fail(self, exc: BaseException) -> None:
        if self._failed is not None:
            return
        self._failed = exc
        _log.error("node %s failed: %r", self.loc, exc)
        with self._inbox_lock:
            self._inbox.clear()
            self._busy = False
        if self._on_failure is not None:
            self._on_failure(exc)

    def _process_next(self, now: int) -> None:
        """Dequeue one message (the receive event) and schedule its output block."""
        if self._failed is not None:
            return
        with self._inbox_lock:
            if not self._inbox:
                self._busy = False
                return
            topic, data, info = self._inbox.popleft()
        binding = self._bindings[topic]
        msg = mk_imm_mesg(topic, binding.from_ros(data))
        recv = self.recorder.record_receive(self.loc, now, msg, ros_name=binding.ros_name, info=info)
        self._state, outs = self.agent.step(self._state, msg)
        if not outs:
            self.scheduler.call_soon(self._process_next)
            return
        # exact cumulative due times, rounded once to the nanosecond (no accumulation)
        base = Fraction(now) + self._proc_ns
        acc = Fraction(0)
        self._pending = len(outs)
        self._tasks.clear()
        for i, m in enumerate(outs):
            acc += m.delay
            due = round(base + acc * NS_PER_S)
            b = self._bindings[m.topic]
            # convert and build the wire message now: fail before sending, and keep the work
            # out of the due instant
            prepared = self._prepare(b, b.to_ros(m.payload))
            self._tasks.append(
                self.scheduler.call_at(due, self._make_send(due, i, m, b, prepared, recv.ref)))

    def _make_send(self, due: int, i: int, m: Message, b: TopicBinding, prepared: Any,
                   cause: EventRef) -> Callable[[int], None]:
        def send(_now: int) -> None:
            if self._failed is not None or self._closed:
                return
            # the send event's time is when the publish call begins (SendRecord.actual_ns)
            t = self.transport.now_ns()
            seq = self._publish(b, prepared)
            t_ret = self.transport.now_ns()
            ev = self.recorder.record_send(self.loc, t, m, start_index=i, cause=cause,
                                           key=SendKey(self.transport.identity, b.ros_name, seq))
            rec = SendRecord(due, t, ev, t_ret)
            self.sends.append(rec)
            self.send_count += 1
            for fn in self._send_listeners:
                fn(rec)
            self._pending -= 1
            if self._pending == 0:
                self._process_next(self.transport.now_ns())
        return send
