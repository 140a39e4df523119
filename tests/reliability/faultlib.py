"""Fault injection for the live loop (real roscore) and for simulated executions.

Live: :class:`FaultyTransport` wraps a real :class:`~roscert.ros.Transport` (``Ros1Transport``)
and breaks the network assumptions on deliveries of one ROS topic — loss, duplication, reordering,
a delay beyond the bound, a clock step — while :class:`FaultyHandler` breaks the controller (a
stalled handler, an exception) and :func:`flood` publishes 10,000 goals per second. Faults act
*above* the transport's sequence numbering: a duplicate carries the same wire key (publisher,
topic, sequence number) as the original, as a transport with sequence numbers (DDS, or a ROS 1
bridge that retransmits) would deliver it. :func:`run_live_fault` runs the iCreate controller in a
:class:`~roscert.ros.LiveLoop` with a simulated robot, records the trace in the loop's crash-safe
trace file, injects one fault and reports whether the monitor
detected it, whether the robot was stopped (zero ``Twist`` observed on ``/cmd_vel`` after the
breach) and whether every event recorded before the fault is on disk.

Simulated: :func:`sim_fault` takes a simulated execution of the iCreate CPS, applies the same
fault classes to its trace (an exact model: removed, copied, swapped or shifted events) and checks
that ``CPS.check`` and a :class:`~roscert.ros.RuntimeMonitor` replaying the events both detect it.

Used by ``tests/reliability/test_faults.py`` and ``benchmarks/faults.py``.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from fractions import Fraction
from pathlib import Path
from typing import Any

from roscert.agents import QInterval
from roscert.geometry import Cart2D
from roscert.loe import Event, EventKind, JsonlTraceWriter, Message, Trace, recover_jsonl
from roscert.ros import (
    LiveLoop,
    LoopNames,
    MonitorBounds,
    ReceiveInfo,
    RosData,
    RuntimeMonitor,
    TopicBinding,
    Transport,
    bind,
    pose_stamped_cart2d,
    twist_polar2d,
)

Q = Fraction
FAULTS = ("none", "loss", "duplicate", "reorder", "delay", "clock_jump", "stalled_handler",
          "handler_exception", "flood")


# ---------------------------------------------------------------------------------------------
# live: a transport that breaks the network


@dataclass
class NetFault:
    """One network fault on deliveries of ``ros_name``: ``kind`` (``loss``, ``duplicate``,
    ``reorder``, ``delay``, ``clock_jump``) at the ``nth`` delivery (0-based); ``seconds`` is the
    extra delay (``delay``), the hold time limit (``reorder``) or the clock step (``clock_jump``)."""

    kind: str
    ros_name: str
    nth: int = 0
    seconds: float = 0.3
    fired_ns: int | None = None


class FaultyTransport:
    """A :class:`~roscert.ros.Transport` that forwards to ``inner`` and applies ``fault``."""

    def __init__(self, inner: Transport, fault: NetFault | None) -> None:
        self.inner = inner
        self.identity = inner.identity
        self.fault = fault
        self._offset_ns = 0
        self._lock = threading.Lock()

    def now_ns(self) -> int:
        return self.inner.now_ns() + self._offset_ns

    def advertise(self, binding: TopicBinding) -> None:
        self.inner.advertise(binding)

    def publish(self, binding: TopicBinding, data: dict[str, Any]) -> int:
        return self.inner.publish(binding, data)

    def wait_for_subscribers(self, binding: TopicBinding, count: int, timeout: float) -> bool:
        return self.inner.wait_for_subscribers(binding, count, timeout)

    def close(self) -> None:
        """Does not close ``inner`` (the test process's one rospy node)."""

    def subscribe(self, binding: TopicBinding,
                  callback: Callable[[RosData, ReceiveInfo], None]) -> None:
        f = self.fault
        if f is None or f.ros_name != binding.ros_name:
            def shifted(data: RosData, info: ReceiveInfo) -> None:
                callback(data, self._stamp(info))
            self.inner.subscribe(binding, shifted)
            return
        count = [0]
        held: list[tuple[RosData, ReceiveInfo]] = []

        def later(data: RosData, info: ReceiveInfo, s: float) -> None:
            def go() -> None:
                callback(data, ReceiveInfo(info.sender, info.seq, self.now_ns()))
            threading.Timer(s, go).start()

        def faulty(data: RosData, info: ReceiveInfo) -> None:
            info = self._stamp(info)
            with self._lock:
                n = count[0]
                count[0] += 1
            if n == f.nth:
                f.fired_ns = info.arrival_ns
                if f.kind == "loss":
                    return
                if f.kind == "duplicate":
                    callback(data, info)
                    callback(data, info)
                    return
                if f.kind == "delay":
                    later(data, info, f.seconds)
                    return
                if f.kind == "reorder":
                    held.append((data, info))
                    return
                if f.kind == "clock_jump":  # the clock steps forward: every later reading too
                    step = round(f.seconds * 1e9)
                    self._offset_ns += step
                    info = ReceiveInfo(info.sender, info.seq, info.arrival_ns + step)
            callback(data, info)
            if held and f.kind == "reorder" and n == f.nth + 1:
                d, i = held.pop()
                callback(d, ReceiveInfo(i.sender, i.seq, self.now_ns()))

        self.inner.subscribe(binding, faulty)

    def _stamp(self, info: ReceiveInfo) -> ReceiveInfo:
        if not self._offset_ns:
            return info
        return ReceiveInfo(info.sender, info.seq, info.arrival_ns + self._offset_ns)


# ---------------------------------------------------------------------------------------------
# live: a handler that breaks


@dataclass
class FaultyHandler:
    """Wrap a handler: on the ``nth`` message, ``stall`` for ``seconds`` or raise."""

    inner: Any
    kind: str  # "stalled_handler" or "handler_exception"
    nth: int = 0
    seconds: float = 1.5
    calls: int = 0
    fired_ns: int | None = None

    def handle(self, state: Any, msg: Message) -> tuple[Any, list[Message]]:
        n = self.calls
        self.calls += 1
        if n == self.nth:
            self.fired_ns = time.monotonic_ns()
            if self.kind == "stalled_handler":
                time.sleep(self.seconds)
            else:
                raise RuntimeError("injected handler failure")
        result: tuple[Any, list[Message]] = self.inner.handle(state, msg)
        return result


# ---------------------------------------------------------------------------------------------
# live: the scenario


@dataclass
class LiveResult:
    """One live fault run: ``detected`` (the monitor's verdict is void), ``first`` (the first
    breach, as text), ``stopped`` (a zero Twist observed on /cmd_vel after the breach and no
    non-zero one after it), ``data_kept`` (every event recorded before the fault is in the
    crash-safe trace file), counts and the detection latency (seconds from the fault)."""

    fault: str
    detected: bool
    first: str
    assumptions: tuple[str, ...]
    stopped: bool
    data_kept: bool
    events: int
    events_before_fault: int
    latency_s: float | None
    twists: int = 0
    notes: list[str] = field(default_factory=list)


FLOOD_RATE = 10_000  # goals per second


def flood(transport: Transport, goal: TopicBinding, n: int, rate: float = FLOOD_RATE) -> float:
    """Publish ``n`` goals at ``rate`` per second (paced in 10 ms slices); returns the rate
    achieved."""
    data = goal.to_ros(Cart2D(Q(1, 10), Q(0)))
    native = getattr(transport, "publish_native", None)
    msg = None
    if native is not None:  # ROS 1: build the genpy message once, as a fast publisher would
        from roscert.ros._ros1 import message_class, to_native

        msg = to_native(message_class(goal.ros_type), data)

    def send() -> None:
        if native is not None:
            native(goal.ros_name, msg)
        else:
            transport.publish(goal, data)
    t0 = time.monotonic()
    per_slice = max(1, int(rate / 100))
    sent = 0
    while sent < n:
        for _ in range(min(per_slice, n - sent)):
            send()
            sent += 1
        due = t0 + sent / rate
        pause = due - time.monotonic()
        if pause > 0:
            time.sleep(pause)
    return n / max(1e-9, time.monotonic() - t0)


def run_live_fault(ros1: Any, fault: str, tmp: Path, *, prefix: str,
                   flood_n: int = FLOOD_RATE, settle: float = 1.2) -> LiveResult:
    """Run the iCreate controller (``roscert.robots.icreate.ros_example``) on ``ros1`` with one
    ``fault`` (one of :data:`FAULTS`); ROS names are put under ``prefix`` so runs do not mix."""
    from roscert.robots.icreate import ros_example
    from roscert.sim import make_plant

    ex = ros_example()
    names = LoopNames(goal=f"{prefix}/goal", velocity=f"{prefix}/vel", cmd_vel=f"{prefix}/cmd_vel",
                      odom=f"{prefix}/odom", heartbeat=f"{prefix}/hb")
    net = None
    if fault in ("loss", "duplicate", "reorder", "delay"):
        net = NetFault(fault, names.velocity, nth=0, seconds=0.3 if fault == "delay" else 2.0)
    elif fault == "clock_jump":
        net = NetFault(fault, names.velocity, nth=0, seconds=2.0)
    tr = FaultyTransport(ros1, net)
    agent = ex.agent
    bad: FaultyHandler | None = None
    if fault in ("stalled_handler", "handler_exception"):
        bad = FaultyHandler(agent.handler, fault, nth=0)
        agent = replace(agent, handler=bad)
    # loopback delivery is ~1 ms but the machine is shared: bounds with room for scheduling noise
    bounds = MonitorBounds(delivery=QInterval(Q(0), Q(1, 20)), send_tolerance=Q(1, 20))
    twists: list[tuple[int, float, float]] = []
    tw = bind(ex.velocity_topic, names.cmd_vel, twist_polar2d())
    ros1.subscribe(tw, lambda d, i: twists.append((i.arrival_ns, d["linear"]["x"],
                                                   d["angular"]["z"])))
    trace_file = tmp / f"{fault}.jsonl"
    loop = LiveLoop(tr, agent, target_topic=ex.target_topic, velocity_topic=ex.velocity_topic,
                    actuator=ex.actuator, plant=make_plant("nominal"), bounds=bounds, names=names,
                    trace_file=trace_file)
    # what the loop's crash-safe file must hold, seen independently of its writer: every event
    # as linked listeners get it (a receive that raced its send comes once its cause is known)
    seen: list[Event] = []
    loop.recorder.add_listener(lambda e, k: seen.append(e), linked=True)
    stop_ns: list[int] = []
    loop.driver.add_stop_listener(lambda reason: stop_ns.append(ros1.now_ns()))
    goal = bind(ex.target_topic, names.goal, pose_stamped_cart2d())
    ros1.advertise(goal)
    ros1.wait_for_subscribers(goal, 1, 5)
    notes: list[str] = []
    flood_ns = 0
    try:
        # target straight ahead: no turn, drive 1/10 m at 1/10 m/s (velocity sends 0 s, 1 s, 2 s)
        ros1.publish(goal, goal.to_ros(Cart2D(Q(1, 10), Q(0))))
        flooder = None
        if fault == "flood":  # from another thread, so the loop keeps polling meanwhile
            time.sleep(0.2)
            flood_ns = ros1.now_ns()
            rates: list[float] = []
            flooder = threading.Thread(target=lambda: rates.append(flood(ros1, goal, flood_n)))
            flooder.start()
        deadline = time.monotonic() + settle + (0.5 if fault == "none" else 2.5)
        while time.monotonic() < deadline:
            loop.poll()
            v = loop.verdict()
            if not v.valid and fault != "none" and time.monotonic() > deadline - 2.5 + 0.0:
                break
            time.sleep(0.02)
        if flooder is not None:
            flooder.join()
            notes.append(f"{flood_n} goals at {rates[0]:.0f}/s")
        time.sleep(0.3)  # let the zero Twist stream be observed
        loop.poll()
        if fault == "flood":
            notes.append(f"{loop.goals_rejected} goals rejected by the goal gate")
    finally:
        v = loop.verdict()
        loop.close()
        events = list(seen)
    fired = (net.fired_ns if net is not None else bad.fired_ns if bad is not None
             else flood_ns if fault == "flood" else None)
    recorded = recover_jsonl(trace_file).trace
    # events recorded before the fault: every one must be in the file
    if fired is None:
        before = events
    else:
        t_fault = loop.clock.to_time(max(fired, loop.clock.epoch_ns))  # before any clock step
        before = [e for e in events if e.time <= t_fault]
    kept_all = {(e.loc, e.index) for e in recorded}
    data_kept = all((e.loc, e.index) in kept_all and recorded.get(e.ref) == e for e in before)
    first = str(v.first) if v.first else ""
    latency = None
    stopped = False
    if v.first is not None and stop_ns:
        # the driver latched its stop at stop_ns (before close()); TCPROS is FIFO, so from the
        # first zero Twist observed after that moment on, every Twist must be zero
        after = [(x, z) for t, x, z in twists if t >= stop_ns[0]]
        zero = [i for i, (x, z) in enumerate(after) if x == 0.0 and z == 0.0]
        stopped = bool(zero) and all(x == 0.0 and z == 0.0 for x, z in after[zero[0]:])
        if fired is not None:
            latency = (stop_ns[0] - fired) / 1e9
    return LiveResult(fault, not v.valid, first, tuple(dict.fromkeys(b.assumption
                                                                      for b in v.breaches)),
                      stopped, data_kept, len(events), len(before), latency, len(twists), notes)


# ---------------------------------------------------------------------------------------------
# simulated: the same fault classes applied to a simulated execution of the iCreate CPS


@dataclass
class SimResult:
    fault: str
    check_detects: tuple[str, ...]   # checkers of CPS.check that report a violation
    monitor_detects: tuple[str, ...]  # assumptions the replayed RuntimeMonitor reports
    stopped: bool                     # the monitor called stop
    data_kept: bool                   # the events before the fault survive in the trace file


def _reindexed(events: list[Event]) -> list[Event]:
    """Renumber each location's events 0, 1, … in time order, keeping cause links consistent."""
    by_loc: dict[Any, list[Event]] = {}
    for e in sorted(events, key=lambda e: (e.time, e.index)):
        by_loc.setdefault(e.loc, []).append(e)
    remap: dict[tuple[Any, int], int] = {}
    for loc, evs in by_loc.items():
        for i, e in enumerate(evs):
            remap[(loc, e.index)] = i
    out = []
    for loc, evs in by_loc.items():
        for i, e in enumerate(evs):
            cause = e.cause
            if cause is not None and (cause.loc, cause.index) in remap:
                cause = replace(cause, index=remap[(cause.loc, cause.index)])
            out.append(Event(loc, i, e.time, e.kind, e.message, e.start_index, cause))
    return out


def mutate_trace(trace: Trace, fault: str, loc_hw: Any, loc_sw: Any) -> tuple[list[Event], Fraction]:
    """The trace with ``fault`` applied and the time the fault happens (seconds)."""
    evs = list(trace)
    recv = [e for e in trace.at(loc_hw) if e.is_receive]
    sw = list(trace.at(loc_sw))
    sends = [e for e in sw if e.is_send]
    if fault == "none":
        return evs, max(e.time for e in evs) + 1
    if fault == "loss":
        r = recv[1]
        return _reindexed([e for e in evs if e is not r]), r.time
    if fault == "duplicate":
        r = recv[1]
        return _reindexed(evs + [replace(r, time=r.time + Q(1, 1000))]), r.time
    if fault == "reorder":
        a, b = recv[1], recv[2]
        rest = [e for e in evs if e is not a and e is not b]
        return _reindexed(rest + [replace(a, message=b.message, cause=b.cause),
                                  replace(b, message=a.message, cause=a.cause)]), a.time
    if fault == "delay":
        r = recv[1]
        return _reindexed([e for e in evs if e is not r] + [replace(r, time=r.time + Q(1, 2))]), r.time
    if fault == "clock_jump":  # the controller's clock steps back 1/2 s after its first send
        t0 = sends[0].time
        return ([replace(e, time=e.time - Q(1, 2)) if e.loc == loc_sw and e.time > t0 else e
                 for e in evs]), t0
    if fault == "stalled_handler":  # the block's sends go out 1 s late
        t0 = sends[1].time
        return ([replace(e, time=e.time + 1) if e.loc == loc_sw and e.is_send and e.time >= t0
                 else e for e in evs]), t0
    if fault == "handler_exception":  # the handler died after its first send
        t0 = sends[0].time
        dropped = {s.ref for s in sends[1:]}
        return _reindexed([e for e in evs if e.ref not in dropped and
                           (e.cause not in dropped or e.is_send)]), t0
    if fault == "flood":  # 10,000 targets in one second arrive at the controller
        first = sw[0]
        ext = [Event("EXTERNALCMD", 1 + k, first.time + Q(k, 10_000), EventKind.SEND,
                     first.message, k + 1, None) for k in range(10_000)]
        rcv = [Event(loc_sw, 0, first.time + Q(k, 10_000) + Q(1, 1000), EventKind.RECEIVE,
                     first.message, None, None) for k in range(10_000)]
        return _reindexed(evs + ext + rcv), first.time
    raise ValueError(fault)


def sim_fault(fault: str, tmp: Path) -> SimResult:
    """Simulate the iCreate CPS (target (1, 1), default parameters), apply ``fault``, and check."""
    from roscert.cps import Execution
    from roscert.robots.icreate import DEFAULT_PARAMS, MOVABLEBASE, SWNODE, controller, icreate_cps
    from roscert.ros._runner import SendKey
    from roscert.sim import simulate

    cps = icreate_cps(Cart2D(Q(1), Q(1)), DEFAULT_PARAMS)
    ex = simulate(cps, "nominal")
    events, t_fault = mutate_trace(ex.trace, fault, MOVABLEBASE, SWNODE)
    bad = Execution(ex.physics, Trace(events))
    rep = cps.check(bad)
    checks = tuple(k for k, vs in rep.violations.items() if vs)
    # the live monitor, fed the events in time order as a recorder would (wire keys: the send's
    # location and per-topic index stand for publisher and sequence number)
    stops: list[str] = []
    from roscert.robots.icreate import VELOCITY

    bounds = MonitorBounds(delivery=_delivery_interval(cps), watched_topics=(VELOCITY,))
    mon = RuntimeMonitor(bounds, agents={SWNODE: controller(DEFAULT_PARAMS)}, stop=stops.append)
    failed = False
    path = tmp / f"sim-{fault}.jsonl"
    seq: dict[Any, int] = {}
    with JsonlTraceWriter(path, flush_every=64) as w:
        for e in sorted(events, key=lambda e: (e.time, e.is_receive)):
            key = None
            if e.is_send:
                n = seq.get((e.loc, e.message.topic.name), 0)
                seq[(e.loc, e.message.topic.name)] = n + 1
                key = SendKey(str(e.loc), e.message.topic.name, n)
                _SEND_KEYS[e.ref] = key
            elif e.cause is not None and e.cause in _SEND_KEYS:
                key = _SEND_KEYS[e.cause]
            if fault == "handler_exception" and not failed and e.time > t_fault:
                failed = True  # what NodeRunner's on_failure reports live (LiveLoop wires it)
                mon.fail("handler", t_fault, "controller handler raised RuntimeError")
            mon.poll(e.time)  # time passes: overdue watched sends are reported
            mon.on_event(e, key)
            w.write(e)
        mon.poll(max(e.time for e in events) + 1)
    _SEND_KEYS.clear()
    v = mon.verdict()
    kept = recover_jsonl(path).trace
    before = [e for e in events if e.time < t_fault]
    data_kept = all(kept.get(e.ref) == e for e in before)
    return SimResult(fault, checks, tuple(dict.fromkeys(b.assumption for b in v.breaches)),
                     bool(stops), data_kept)


_SEND_KEYS: dict[Any, Any] = {}


def _delivery_interval(cps: Any) -> QInterval:
    b = cps.network.bounds("SWNODE", "MOVABLEBASE")
    return QInterval(b.lo, b.hi)
