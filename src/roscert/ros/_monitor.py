"""Runtime monitor (ModelPlex-style): watch a live run's assumptions and void its certificate.

A certificate for a CPS holds only for executions that satisfy its assumptions. Three of them can be
observed on a live run, and the monitor checks each event as it is recorded (a
:class:`~roscert.ros._runner.TraceRecorder` listener), in exact rational arithmetic:

* ``accDelDelay`` — every receive whose delivering send was recorded (``cause`` known) has delivery
  delay ``δ = t_recv − t_send`` within ``delivery`` (for the iCreate:
  ``|δ − expectedDelivDelay| ≤ delivDelayVar``, i.e. ``[expected − var, expected + var]``); and,
  via :meth:`RuntimeMonitor.poll`, no send on a watched topic stays undelivered past the bound's
  upper end. ``δ`` includes inbox queueing, which ``SwSemantics`` charges to delivery (see
  :mod:`roscert.ros._runner`). Receives from outside peers (no recorded send) cannot be checked
  and are counted in :attr:`MonitorVerdict.unchecked_receives`.
* ``timingAcc`` — every send of a monitored software agent happens within ``timingAcc`` of
  ``t_recv + procTime + Σ_{j≤i} d_j`` (``SwSemantics``, spec §1.6);
* ``odomEnvelope`` — every odometry sample lies in the caller's envelope (e.g. the verifier's
  reachability box);
* ``EOReliableDelivery`` — each send is received at most once per receiving location and, per
  (sender, topic), in publication order (FIFO): a receive carrying a wire key already received
  there is a duplicate, one carrying a smaller sequence number than an earlier receive is
  reordered (loss shows up as ``accDelDelay``: a watched send never delivered);
* ``timeIndexConsistent`` — event times at one location never decrease (a clock stepped back);
* receives from outside peers, which have no recorded send, still bound their delay from below by
  their inbox wait ``t_recv − arrival`` (``arrival``, when given): a wait beyond ``delivery.hi``
  breaks ``accDelDelay`` whatever the sender did (e.g. a flood of goals).

:meth:`RuntimeMonitor.fail` reports a breach observed elsewhere (the controller's handler raised,
the driver lost the controller): the run is then no longer the certified one either.

On the first breach the monitor logs which assumption broke, calls ``stop`` (normally
:meth:`DriverAdapter.stop`, which publishes a zero ``Twist``) and the verdict becomes void. Later
breaches are still collected (the first :data:`MAX_BREACHES` kept, the rest counted).

**Bounded memory.** A live run may last hours, so the monitor keeps per-send and per-receive data
only for ``horizon`` seconds of event time (default 10 s, never less than ``delivery.hi``): a
send's time and wire key (to match its receives), the wire keys received (to tell a duplicate),
receives waiting for their send. That loses no verdict: a receive of a send forgotten by then is
known to be one (its sequence number is at most the highest forgotten one of that publisher and
topic) and was delivered more than ``horizon`` ≥ ``delivery.hi`` after it — an ``accDelDelay``
breach; a watched send still undelivered when forgotten is reported as :meth:`RuntimeMonitor.poll`
would; a duplicate of a message received more than ``horizon`` earlier is reported as
out-of-order (both are ``EOReliableDelivery``); a receive still waiting for its send after
``horizon`` counts as unchecked (an outside peer's).
"""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Protocol

from roscert.agents import QInterval, SoftwareAgent
from roscert.errors import InputError
from roscert.loe import Event, EventRef, Loc, Topic
from roscert.ros._convert import OdomSample
from roscert.ros._runner import SendKey

_log = logging.getLogger("roscert.ros.monitor")

MAX_BREACHES = 1000
"""How many breaches a :class:`RuntimeMonitor` keeps (later ones are counted in
:attr:`MonitorVerdict.dropped_breaches`): a void run must not grow memory either."""


class OdomEnvelope(Protocol):
    """An odometry envelope: ``breach(t, sample)`` is ``None`` when the sample is admitted at event
    time ``t`` (seconds), else a short reason."""

    def breach(self, t: Fraction, sample: OdomSample) -> str | None: ...


@dataclass(frozen=True, slots=True)
class OdomBox:
    """A time-independent box on the odometry pose: ``x``, ``y`` in metres, optional ``theta`` in
    radians (closed intervals of exact rationals)."""

    x: QInterval
    y: QInterval
    theta: QInterval | None = None

    def breach(self, t: Fraction, sample: OdomSample) -> str | None:
        for name, iv, v in (("x", self.x, sample.x), ("y", self.y, sample.y),
                            ("theta", self.theta, sample.theta)):
            if iv is not None and not iv.contains(v):
                return f"odometry {name} = {float(v):.6g} outside [{float(iv.lo):.6g}, {float(iv.hi):.6g}]"
        return None


@dataclass(frozen=True, slots=True)
class MonitorBounds:
    """What the monitor checks. ``delivery`` — admissible delivery delays (seconds) or ``None``;
    ``send_tolerance`` — overrides each agent's ``timingAcc`` (seconds) if given; ``odometry`` — the
    envelope or ``None``; ``watched_topics`` — topics whose every send must be received by a
    recorded location within ``delivery.hi`` (checked by :meth:`RuntimeMonitor.poll`)."""

    delivery: QInterval | None = None
    send_tolerance: Fraction | None = None
    odometry: OdomEnvelope | None = None
    watched_topics: tuple[Topic, ...] = ()

    @staticmethod
    def icreate_delivery(expected: Fraction, variation: Fraction) -> QInterval:
        """The iCreate ``accDelDelay``: ``|δ − expectedDelivDelay| ≤ delivDelayVar``."""
        if expected <= 0 or variation <= 0:
            raise InputError("expectedDelivDelay and delivDelayVar must be > 0",
                             field="delivery", allowed="rationals > 0 (seconds)")
        return QInterval(max(Fraction(0), expected - variation), expected + variation)


@dataclass(frozen=True, slots=True)
class Breach:
    """One broken assumption: its name (``accDelDelay``, ``timingAcc``, ``odomEnvelope``), the event
    concerned (``None`` for an odometry sample), the time (seconds), and a reason in plain words."""

    assumption: str
    event: EventRef | None
    time: Fraction
    reason: str

    def __str__(self) -> str:
        at = f" at {self.event.loc}#{self.event.index}" if self.event else ""
        return f"{self.assumption}{at} (t = {float(self.time):.6f} s): {self.reason}"


@dataclass(frozen=True, slots=True)
class MonitorVerdict:
    """The monitor's result for one run: ``valid`` is ``False`` once any assumption broke (the
    certificate does not apply to this run); ``breaches`` lists them in order; counters say how much
    was checked (``checked_receives``, ``checked_sends``, ``checked_odometry``) and how many receives
    could not be (``unchecked_receives``: no recorded send); ``dropped_breaches`` counts breaches
    after the first :data:`MAX_BREACHES`, which are not kept."""

    valid: bool
    breaches: tuple[Breach, ...]
    checked_receives: int
    checked_sends: int
    checked_odometry: int
    unchecked_receives: int
    dropped_breaches: int = 0

    @property
    def first(self) -> Breach | None:
        return self.breaches[0] if self.breaches else None


class RuntimeMonitor:
    """Check events and odometry against ``bounds`` (module docstring). ``agents`` maps each
    monitored software agent's location to its :class:`SoftwareAgent` (for ``procTime`` and
    ``timingAcc``); ``stop(reason)`` is called once, on the first breach; ``horizon`` (seconds of
    event time) bounds what is remembered (module docstring, *Bounded memory*)."""

    def __init__(self, bounds: MonitorBounds, *, agents: Mapping[Loc, SoftwareAgent[Any]] = {},
                 stop: Callable[[str], None] | None = None,
                 arrival: Callable[[EventRef], Fraction | None] | None = None,
                 horizon: Fraction | int = 10) -> None:
        if isinstance(horizon, bool) or not isinstance(horizon, (int, Fraction)) or horizon <= 0:
            raise InputError(f"horizon must be a rational > 0, got {horizon!r}", field="horizon",
                             allowed="seconds > 0 (exact rational)")
        self.bounds = bounds
        self.horizon = max(Fraction(horizon), bounds.delivery.hi if bounds.delivery else 0)
        self._sent_log: deque[tuple[Fraction, EventRef, SendKey | None]] = deque()
        self._recv_log: deque[tuple[Fraction, tuple[Loc, SendKey]]] = deque()
        self._await_log: deque[tuple[Fraction, SendKey]] = deque()
        self._forgotten: dict[tuple[str, str], int] = {}  # (sender, topic) -> highest seq forgotten
        self._n_dropped = 0
        self._arrival = arrival  # receive -> its arrival time before queueing (seconds)
        self._received: set[tuple[Loc, SendKey]] = set()
        self._last_seq: dict[tuple[Loc, str, str], int] = {}
        self._loc_time: dict[Loc, Fraction] = {}
        self._agents = dict(agents)
        self._stop = stop
        self._lock = threading.Lock()
        self._breaches: list[Breach] = []
        self._send_time: dict[EventRef, Fraction] = {}
        self._key_send: dict[SendKey, EventRef] = {}
        self._awaiting: dict[SendKey, Event] = {}  # receives recorded before their send
        self._undelivered: dict[EventRef, Fraction] = {}
        self._block: dict[Loc, tuple[Fraction, Fraction]] = {}  # loc -> (t_recv + P, Σ d so far)
        self._watched = {t.name for t in bounds.watched_topics}
        self._n_recv = self._n_send = self._n_odom = self._n_unchecked = 0
        self._last_t = Fraction(0)

    # -- inputs ---------------------------------------------------------------------------------

    def on_event(self, ev: Event, key: SendKey | None = None) -> None:
        """:class:`TraceRecorder` listener (``key``: the wire key, see ``add_listener``)."""
        broken: list[Breach] = []
        with self._lock:
            self._last_t = max(self._last_t, ev.time)
            before = self._loc_time.get(ev.loc)
            if before is not None and ev.time < before:
                broken.append(Breach("timeIndexConsistent", ev.ref, ev.time,
                                     f"event time {float(ev.time):.6f} s is before the previous "
                                     f"event's {float(before):.6f} s at {ev.loc} (clock stepped "
                                     f"back)"))
            self._loc_time[ev.loc] = max(ev.time, before) if before is not None else ev.time
            if ev.is_send:
                self._send_time[ev.ref] = ev.time
                self._sent_log.append((ev.time, ev.ref, key))
                if ev.message.topic.name in self._watched:  # before a receive that raced ahead
                    self._undelivered[ev.ref] = ev.time
                if key is not None:
                    self._key_send[key] = ev.ref
                    early = self._awaiting.pop(key, None)
                    if early is not None:
                        self._check_delivery(early, ev.ref, broken)
                agent = self._agents.get(ev.loc)
                block = self._block.get(ev.loc)
                if agent is not None and block is not None:
                    base, acc = block
                    acc += ev.message.delay
                    self._block[ev.loc] = (base, acc)
                    want = base + acc
                    tol = (self.bounds.send_tolerance if self.bounds.send_tolerance is not None
                           else agent.timing_acc)
                    self._n_send += 1
                    if abs(ev.time - want) > tol:
                        broken.append(Breach("timingAcc", ev.ref, ev.time,
                                        f"send {ev.start_index} at {float(ev.time):.6f} s, due "
                                        f"{float(want):.6f} s ± {float(tol):.6g} s "
                                        f"(off by {float(ev.time - want) * 1e3:+.3f} ms)"))
            else:
                agent = self._agents.get(ev.loc)
                if agent is not None:
                    self._block[ev.loc] = (ev.time + agent.proc_time, Fraction(0))
                if key is not None:
                    self._check_fifo(ev, key, broken)
                cause = ev.cause
                if cause is None and key is not None:
                    cause = self._key_send.get(key)
                if cause is not None and cause in self._send_time:
                    self._check_delivery(ev, cause, broken)
                elif key is not None and key.seq <= self._forgotten.get((key.sender,
                                                                        key.ros_name), -1):
                    self._n_recv += 1  # a send of ours, forgotten: older than the horizon
                    if self.bounds.delivery is not None:
                        broken.append(Breach("accDelDelay", ev.ref, ev.time,
                                             f"delivered more than {float(self.horizon):g} s "
                                             f"after its send ({key.ros_name} message "
                                             f"{key.seq})"))
                elif key is not None:
                    self._awaiting[key] = ev
                    self._await_log.append((ev.time, key))
                else:
                    self._n_unchecked += 1
                self._check_wait(ev, broken)
            self._forget(broken)
        for b in broken:
            self._report(b)

    def _check_fifo(self, ev: Event, key: SendKey, out: list[Breach]) -> None:
        if (ev.loc, key) in self._received:
            out.append(Breach("EOReliableDelivery", ev.ref, ev.time,
                              f"duplicate delivery: {key.ros_name} message {key.seq} from "
                              f"{key.sender} was already received at {ev.loc}"))
            return
        self._received.add((ev.loc, key))
        self._recv_log.append((ev.time, (ev.loc, key)))
        link = (ev.loc, key.sender, key.ros_name)
        last = self._last_seq.get(link)
        if last is not None and key.seq < last:
            out.append(Breach("EOReliableDelivery", ev.ref, ev.time,
                              f"out-of-order delivery (not FIFO): {key.ros_name} message "
                              f"{key.seq} from {key.sender} after message {last}"))
        self._last_seq[link] = key.seq if last is None else max(last, key.seq)

    def _forget(self, out: list[Breach]) -> None:
        """(Lock held.) Drop what is older than the horizon (module docstring)."""
        limit = self._last_t - self.horizon
        d = self.bounds.delivery
        sl = self._sent_log
        while sl and sl[0][0] < limit:
            t, ref, key = sl.popleft()
            self._send_time.pop(ref, None)
            if key is not None:
                self._key_send.pop(key, None)
                link = (key.sender, key.ros_name)
                self._forgotten[link] = max(self._forgotten.get(link, -1), key.seq)
            ts = self._undelivered.pop(ref, None)
            if ts is not None and d is not None:
                out.append(Breach("accDelDelay", ref, self._last_t,
                                  f"not delivered {float(self._last_t - ts) * 1e3:.3f} ms after "
                                  f"the send (bound {float(d.hi) * 1e3:.3f} ms)"))
        rl = self._recv_log
        while rl and rl[0][0] < limit:
            self._received.discard(rl.popleft()[1])
        al = self._await_log
        while al and al[0][0] < limit:
            if self._awaiting.pop(al.popleft()[1], None) is not None:
                self._n_unchecked += 1

    def retained(self) -> int:
        """How many per-event objects the monitor holds now: bounded by the event rate times
        ``horizon``, not by the run's length."""
        with self._lock:
            return (len(self._received) + len(self._send_time) + len(self._key_send)
                    + len(self._awaiting) + len(self._undelivered) + len(self._sent_log)
                    + len(self._recv_log) + len(self._await_log) + len(self._breaches))

    def _check_wait(self, ev: Event, out: list[Breach]) -> None:
        d = self.bounds.delivery
        if d is None or self._arrival is None:
            return
        arrived = self._arrival(ev.ref)
        if arrived is not None and ev.time - arrived > d.hi:
            out.append(Breach("accDelDelay", ev.ref, ev.time,
                              f"waited {float(ev.time - arrived) * 1e3:.3f} ms in the inbox "
                              f"before processing, beyond the delivery bound "
                              f"{float(d.hi) * 1e3:.3f} ms"))

    def _check_delivery(self, recv: Event, send: EventRef, out: list[Breach]) -> None:
        t_send = self._send_time[send]
        self._undelivered.pop(send, None)
        self._n_recv += 1
        d = self.bounds.delivery
        delta = recv.time - t_send
        if d is not None and not d.contains(delta):
            out.append(Breach("accDelDelay", recv.ref, recv.time,
                              f"delivery delay {float(delta) * 1e3:.3f} ms outside "
                              f"[{float(d.lo) * 1e3:.3f}, {float(d.hi) * 1e3:.3f}] ms"))

    def on_odometry(self, t: Fraction, sample: OdomSample) -> None:
        """Check one odometry sample received at event time ``t`` (seconds)."""
        env = self.bounds.odometry
        if env is None:
            return
        with self._lock:
            self._n_odom += 1
            self._last_t = max(self._last_t, t)
        why = env.breach(t, sample)
        if why is not None:
            self._report(Breach("odomEnvelope", None, t, why))

    def poll(self, t: Fraction) -> None:
        """At time ``t`` (seconds), report watched sends still undelivered past ``delivery.hi``."""
        d = self.bounds.delivery
        late: list[Breach] = []
        with self._lock:
            self._last_t = max(self._last_t, t)
            self._forget(late)
            for ref, ts in list(self._undelivered.items()):
                if d is not None and t - ts > d.hi:
                    del self._undelivered[ref]
                    late.append(Breach("accDelDelay", ref, t,
                                       f"not delivered {float(t - ts) * 1e3:.3f} ms after the send "
                                       f"(bound {float(d.hi) * 1e3:.3f} ms)"))
        for b in late:
            self._report(b)

    def fail(self, assumption: str, t: Fraction, reason: str) -> None:
        """Report a breach observed outside the event stream (at time ``t``, seconds), e.g.
        ``"handler"`` when the controller's handler raised or ``"controllerAlive"`` when the
        driver lost the controller; it voids the run and stops the robot like any other."""
        self._report(Breach(assumption, None, t, reason))

    # -- result ---------------------------------------------------------------------------------

    def _report(self, b: Breach) -> None:
        with self._lock:
            first = not self._breaches
            if len(self._breaches) < MAX_BREACHES:
                self._breaches.append(b)
            else:
                self._n_dropped += 1
        _log.error("assumption broken, certificate void for this run: %s", b)
        if first and self._stop is not None:
            self._stop(f"monitor: {b}")

    def verdict(self) -> MonitorVerdict:
        with self._lock:
            return MonitorVerdict(not self._breaches, tuple(self._breaches), self._n_recv,
                                  self._n_send, self._n_odom,
                                  self._n_unchecked + len(self._awaiting), self._n_dropped)
