"""The discrete-event simulator: runs any :class:`roscert.cps.CPS` and produces an
:class:`roscert.cps.Execution` that satisfies its axioms and specs (a **checked** run once
``CPS.check`` agrees; never a proof).

Semantics realised (spec §1.4–§1.7), with every time an exact rational:

* software agents run their real handlers, state threaded; a receive at ``t`` produces the block
  of sends ``t + procTime + Σ_{j≤i} d_j + jitter_i`` with ``|jitter_i| ≤ timingAcc``
  (``SwSemantics``), and no receive is started while the block is pending — a message that
  arrives meanwhile waits, the wait counted as delivery delay (spec §1.6);
* every send is delivered to every subscriber (multicast is permitted) after a delay inside
  ``accDelDelay`` of the link, first-in first-out per link (``EOReliableDelivery``);
* events at one location are at least ``minGap`` apart and all happen after ``minGap``
  (``eventSpacing``); the simulator postpones a receive to keep this, and raises
  :class:`InfeasibleRun` when the spec's bounds leave no room;
* actuator devices: every command starts a ``changesTo`` phase per actuated signal (from the
  spec's ``phases_for(tm, end, cmd, before)`` with its ``signals`` when it has them — constant
  time per command — else from the device's envelope), unless the spec's optional
  ``starts_phase(local_events)`` says the last receive starts none (e.g. a motor that ignores a
  repeat of the command in force); the plant picks the signal within it; physics is assembled
  from the signals;
* sensor devices (a :class:`~roscert.cps.DeviceAgent` that publishes): their
  :class:`~roscert.cps.SensorEmission` gives the window of the next send from the physics as
  planned so far; the plant picks a time in it; the plan is redone after each of the device's
  sends and whenever an actuated signal changes (a planned send whose window did not change is
  kept).

Times are kept internally as integers over one common denominator (exact, no re-normalisation
in the hot loop); the denominator grows when a value off the current grid appears. A send time
whose interval reaches past the delivery deadline of a message already in flight to the sender
is offered only up to that deadline (minus ``minGap``), so the waiting message stays receivable;
apart from that cap (which only narrows intervals when messages wait for a busy agent) a seed
gives the same run as before the integer-time rewrite.
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, TypeVar

from roscert.agents import EnvelopePhase, SoftwareAgent
from roscert.cps import CPS, DeviceAgent, Execution, ExternalAgent, SendWindow, SensorEmission
from roscert.errors import InputError, SpecError
from roscert.loe import (
    Event,
    EventKind,
    EventRef,
    Loc,
    Message,
    Trace,
    in_interval,
    interval_empty,
)
from roscert.physics import PiecewisePolynomial
from roscert.sim._plants import Plant, make_plant

Q = Fraction
T = TypeVar("T")

_EXT, _SEND, _RECV, _EMIT = 0, 1, 2, 3


class InfeasibleRun(SpecError):
    """The CPS's timing bounds leave no admissible time for an event (e.g. a message cannot be
    delivered within ``accDelDelay`` because its receiver is busy, or ``procTime + timingAcc <
    minGap``). The message names the location and the bound."""


@dataclass
class _Loc:
    events: list[Event] = field(default_factory=list)
    state: Any = None
    last: int | None = None        # ticks of the last event
    busy_until: int | None = None  # ticks of the last pending send of a block
    pending: int = 0
    busy_lo: int | None = None     # legacy agents: the earliest tick the pending send may move to
    send_token: int = 0            # legacy agents: the current pending send (a move bumps it)


class _InFlight:
    __slots__ = ("send", "arrival", "latest", "latest_open")

    def __init__(self, send: Event, arrival: int, latest: int, latest_open: bool) -> None:
        self.send = send
        self.arrival = arrival
        self.latest = latest
        self.latest_open = latest_open


@dataclass
class _Plan:
    """A sensor's planned next send: its window, the chosen tick time (``None``: beyond the
    horizon) and the token its heap entry carries (a re-plan bumps it)."""

    window: SendWindow
    time: int | None
    token: int


def _same_window(a: SendWindow, b: SendWindow) -> bool:
    return (a.lo == b.lo and a.hi == b.hi and a.lo_open == b.lo_open and a.hi_open == b.hi_open
            and a.message == b.message)


class Simulator:
    """Simulate ``cps`` with ``plant`` (a :class:`Plant` or a registered name).

    ``until`` (seconds) stops the run at that time (the execution is then a prefix, and in-flight
    messages are missing from it). ``horizon`` (seconds) stops sensor emissions after that time
    but finishes everything in flight, so the trace is complete (check it with specs observed up
    to ``horizon``, e.g. the train's ``ProximitySensor(horizon=…)``); a CPS whose sensors could
    fire forever needs one of the two. ``max_events`` guards against runaway systems.
    """

    def __init__(self, cps: CPS, plant: Plant | str = "nominal", *, seed: int | None = None,
                 until: Fraction | None = None, horizon: Fraction | None = None,
                 max_events: int = 10**7) -> None:
        self.cps = cps
        self.plant: Plant = make_plant(plant, seed=seed) if isinstance(plant, str) else plant
        self.until = until
        self.horizon = horizon
        self.max_events = max_events
        self._emitters: dict[Loc, tuple[DeviceAgent, SensorEmission]] = {}
        for loc, a in cps.agents.items():
            if isinstance(a, DeviceAgent) and a.publishes:
                model = a.emission_model()
                if model is None:
                    raise SpecError(f"device {loc!r} publishes {[t.name for t in a.publishes]} "
                                    f"but has no emission model", field=f"{loc}.emission",
                                    allowed="a SensorEmission (e.g. ZoneAlert) or a spec with "
                                            "next_send")
                if cps.physics is None:
                    raise SpecError(f"sensor {loc!r} needs a physical model to sense",
                                    field="physics", allowed="CPSBuilder.physics(...)")
                self._emitters[loc] = (a, model)
        # run state (reset by run())
        self._L = 1
        self._heap: list[tuple[int, int, int, Any]] = []
        self._channels: dict[tuple[Loc, Loc], deque[_InFlight]] = {}
        self._locs: dict[Loc, _Loc] = {}
        self._ext_last: dict[Loc, int] = {}
        self._plans: dict[Loc, _Plan | None] = {}
        self._physics_version = 0
        self._physics_cache: tuple[int, Any] | None = None
        self._scales: dict[tuple[Loc, str], Fraction] = {}

    # -- exact integer time ------------------------------------------------------------------
    def _tk(self, q: Fraction) -> int:
        """``q`` in ticks of ``1/L``, growing ``L`` when ``q`` is off the grid. Callers convert
        first and read tick-valued state afterwards (a growth rescales that state; a tick
        value held in a local is scaled by the caller when ``L`` changed)."""
        d = q.denominator
        L = self._L
        if L % d:
            self._rescale(d // math.gcd(L, d))
            L = self._L
        return q.numerator * (L // d)

    def _fr(self, t: int) -> Fraction:
        return Fraction(t, self._L)

    def _rescale(self, f: int) -> None:
        self._L *= f
        # scaling every key by f > 0 keeps the heap order, so the list stays a heap
        self._heap = [(t * f, k, s, d) for t, k, s, d in self._heap]
        for ch in self._channels.values():
            for fl in ch:
                fl.arrival *= f
                fl.latest *= f
        for st in self._locs.values():
            if st.last is not None:
                st.last *= f
            if st.busy_until is not None:
                st.busy_until *= f
            if st.busy_lo is not None:
                st.busy_lo *= f
        for loc in self._ext_last:
            self._ext_last[loc] *= f
        for p in self._plans.values():
            if p is not None and p.time is not None:
                p.time *= f
        self._retick()

    def _retick(self) -> None:
        """Recompute the constants kept in ticks (after the denominator changed)."""
        L = self._L
        net = self.cps.network
        self._gap = net.min_gap.numerator * (L // net.min_gap.denominator)
        self._links: dict[tuple[Loc, Loc], tuple[int, int, bool, bool]] = {}
        self._until_t = None if self.until is None else self._tk_const(self.until)
        self._horizon_t = None if self.horizon is None else self._tk_const(self.horizon)

    def _tk_const(self, q: Fraction) -> int:
        # constants were folded into L at the start, or L grew by a multiple since
        return q.numerator * (self._L // q.denominator)

    def _initial_base(self) -> int:
        """A common denominator of every constant of the CPS and the plant's time grid."""
        dens = {self.cps.network.min_gap.denominator}
        net = self.cps.network
        for b in [net.delay, *net.links.values()]:
            dens.update((b.lo.denominator, b.hi.denominator))
        for a in self.cps.agents.values():
            if isinstance(a, SoftwareAgent):
                dens.update((Q(a.proc_time).denominator, Q(a.timing_acc).denominator))
            elif isinstance(a, ExternalAgent):
                for s in a.sends:
                    dens.update((s.window.lo.denominator, s.window.hi.denominator))
        for q in (self.until, self.horizon):
            if q is not None:
                dens.add(Q(q).denominator)
        L = 1
        for d in dens:
            L = L * d // math.gcd(L, d)
        grid: int = int(getattr(self.plant, "time_grid", 1))
        return L * grid

    # -- bookkeeping -------------------------------------------------------------------------
    def _push(self, time: int, kind: int, data: Any) -> None:
        self._seq += 1
        heapq.heappush(self._heap, (time, kind, self._seq, data))

    def _record(self, loc: Loc, time: int, kind: EventKind, msg: Message,
                start_index: int | None, cause: EventRef | None) -> Event:
        st = self._locs[loc]
        e = Event(loc, len(st.events), Fraction(time, self._L), kind, msg, start_index, cause)
        st.events.append(e)
        st.last = time
        self._count += 1
        if self._count > self.max_events:
            raise InputError(f"more than {self.max_events} events", field="max_events",
                             allowed="raise max_events or set until/horizon")
        return e

    def _earliest_at(self, loc: Loc) -> int:
        """The earliest tick a new event may happen at ``loc`` (``eventSpacing``)."""
        st = self._locs[loc]
        gap = self._gap
        t = st.last + gap if st.last is not None else gap
        if st.busy_until is not None and st.busy_until + gap > t:
            t = st.busy_until + gap
        return t

    def _deadline(self, loc: Loc) -> int | None:
        """The latest tick by which every message now in flight to ``loc`` can still be
        received (one tick inside an open delivery bound), or ``None``."""
        dl: int | None = None
        for (_, r), ch in self._channels.items():
            if r != loc or not ch:
                continue
            for fl in ch:
                t = fl.latest - 1 if fl.latest_open else fl.latest
                if dl is None or t < dl:
                    dl = t
        return dl

    def _link(self, sender: Loc, receiver: Loc) -> tuple[int, int, bool, bool]:
        lk = self._links.get((sender, receiver))
        if lk is None:
            b = self.cps.network.bounds(sender, receiver)
            lk = (self._tk_const(b.lo), self._tk_const(b.hi), b.lo_open, b.hi_open)
            self._links[(sender, receiver)] = lk
        return lk

    def _subscribers(self, msg: Message) -> list[Loc]:
        subs = self._subs.get(msg.topic)
        if subs is None:
            subs = self._subs[msg.topic] = self.cps.subscribers(msg.topic)
        return subs

    # -- event handlers ----------------------------------------------------------------------
    def _broadcast(self, e: Event, now: int) -> None:
        """Put ``e`` (sent at tick ``now``) in flight to every subscriber other than the
        sender."""
        src = e.loc
        for r in self._subscribers(e.message):
            if r == src:
                continue
            key = (src, r)
            b = self._bounds.get(key)
            if b is None:
                b = self._bounds[key] = self.cps.network.bounds(src, r)
            n = self._sent_on.get(key, 0)
            self._sent_on[key] = n + 1
            d = self.plant.choose_time("delivery", (src, r, n), b.lo, b.hi, b.lo_open,
                                       b.hi_open)
            L0 = self._L
            dt = self._tk(d)
            if self._L != L0:
                now *= self._L // L0
            lo, hi, lo_open, hi_open = self._link(src, r)
            if not in_interval(dt, lo, hi, lo_open, hi_open):
                raise SpecError(f"plant {self.plant.name} chose delay {d} outside {b}",
                                field="plant", allowed=str(b))
            fl = _InFlight(e, now + dt, now + hi, hi_open)
            if r in self.cps.legacy:
                self._keep_receivable(r, fl, now)
            ch = self._channels.get(key)
            if ch is None:
                ch = self._channels[key] = deque()
            ch.append(fl)
            if len(ch) == 1:
                self._push(fl.arrival, _RECV, key)

    def _keep_receivable(self, loc: Loc, fl: _InFlight, now: int) -> None:
        """A legacy agent busy with an answer that would make ``fl`` unreceivable within its
        delivery bound answers earlier instead (still inside its window ``(t_r, t_r +
        procTime)``): one message at a time, and the answer is due before the next receive.
        The plant chose the send time without knowing of ``fl``; moving it is deterministic,
        so a replay of the plant's choices gives the same run."""
        st = self._locs[loc]
        if st.busy_until is None or st.busy_lo is None:
            return
        dl = fl.latest - 1 if fl.latest_open else fl.latest
        new = dl - self._gap
        if st.busy_until <= new or new < st.busy_lo or new <= now:
            return
        st.busy_until = new
        st.send_token += 1
        self._push(new, _SEND, self._pending_send[loc] + (st.send_token,))

    def _do_recv(self, time: int, link: tuple[Loc, Loc]) -> None:
        sender, loc = link
        ch = self._channels[link]
        fl = ch[0]
        t = self._earliest_at(loc)
        if t > time:
            if t > fl.latest or (fl.latest_open and t == fl.latest):
                raise InfeasibleRun(
                    f"message {fl.send.message.topic.name} from {sender!r} (sent at "
                    f"{fl.send.time}) cannot be received at {loc!r} within the delivery bound "
                    f"{self.cps.network.bounds(sender, loc)}: the location is busy or spaced by "
                    f"minGap until {self._fr(t)}", field=f"{loc}",
                    allowed=f"receive by {self._fr(fl.latest)}")
            self._push(t, _RECV, link)  # postponed: the wait is delivery time
            return
        t = time
        ch.popleft()
        if ch:
            nxt = ch[0].arrival
            self._push(nxt if nxt > t else t, _RECV, link)
        msg = fl.send.message
        e = self._record(loc, t, EventKind.RECEIVE, msg, None, EventRef(sender, fl.send.index))
        agent = self.cps.agents[loc]
        if isinstance(agent, SoftwareAgent):
            self._sw_receive(loc, agent, e, t)
        elif isinstance(agent, DeviceAgent):
            self._device_receive(loc, agent, e)

    def _sw_receive(self, loc: Loc, agent: SoftwareAgent[Any], e: Event, now: int) -> None:
        st = self._locs[loc]
        st.state, outs = agent.step(st.state, e.message)
        if not outs:
            return
        if loc in self.cps.legacy:
            # possibleDeqSendOncePair: one send in the open window (t_recv, t_recv + procTime).
            if len(outs) != 1:
                raise SpecError(f"agent {loc!r} (legacy semantics) answered with {len(outs)} "
                                f"messages", field=f"{loc}.handler", allowed="exactly one")
            gap_q = self.cps.network.min_gap
            if agent.proc_time <= gap_q:
                raise InfeasibleRun(f"agent {loc!r}: procTime {agent.proc_time} leaves no send "
                                    f"time >= minGap = {gap_q} after the receive",
                                    field=f"{loc}.proc_time", allowed=f"> {gap_q}")
            hi_q, hi_open = agent.proc_time, True
            dl = self._deadline(loc)
            if dl is not None:
                # keep the messages already in flight to loc receivable: the send must leave
                # minGap before the earliest of their delivery deadlines
                cap = self._fr(dl - self._gap) - e.time
                if gap_q <= cap < hi_q:
                    hi_q, hi_open = cap, False
            d = self.plant.choose_time("jitter", (loc, e.index, 0), gap_q, hi_q, False, hi_open)
            L0 = self._L
            dt = self._tk(d)
            if self._L != L0:
                now *= self._L // L0
            when = now + dt
            st.send_token += 1
            self._pending_send[loc] = (loc, outs[0], 0, e.ref)
            self._push(when, _SEND, (loc, outs[0], 0, e.ref, st.send_token))
            st.busy_until, st.pending = when, 1
            st.busy_lo = now + self._gap
            return
        acc = agent.timing_acc
        neg = self._neg_acc.get(loc)
        if neg is None:
            neg = self._neg_acc[loc] = -Q(acc)
        # every plant choice and every delay first (a new denominator rescales the ticks) ...
        choose = self.plant.choose_time
        idx = e.index
        n_out = len(outs)
        last_hi: Fraction = acc
        dl = self._deadline(loc)
        if dl is not None:
            # as in the legacy case: the block's last send leaves room for the messages in
            # flight to loc (ideal time of the last send: procTime + all delays)
            ideal_last = e.time + agent.proc_time + sum((m.delay for m in outs), Q(0))
            cap = self._fr(dl - self._gap) - ideal_last
            if neg <= cap < acc:
                last_hi = cap
        jit = [choose("jitter", (loc, idx, k), neg, acc if k < n_out - 1 else last_hi)
               for k in range(n_out)]
        L0 = self._L
        tk = self._tk
        while True:   # until no conversion grew the denominator (each growth is final)
            L1 = self._L
            delays = [tk(m.delay) for m in outs]
            jit_t = [tk(j) for j in jit]
            if self._L == L1:
                break
        if self._L != L0:
            now *= self._L // L0
        acc_t = self._tk_const(Q(acc))
        proc_t = self._tk_const(Q(agent.proc_time))
        # ... then the tick arithmetic
        gap = self._gap
        start = now
        prev = start
        total = 0
        ref = e.ref
        for k, m in enumerate(outs):
            total += delays[k]
            ideal = start + proc_t + total
            lo = prev + gap - ideal
            if lo < -acc_t:
                lo = -acc_t
            if lo > acc_t:
                raise InfeasibleRun(
                    f"agent {loc!r}: send {k} of the block started at {e.time} must be within "
                    f"timingAcc = {acc} of {self._fr(ideal)} but also >= {self._fr(prev + gap)} "
                    f"(minGap after the previous event)", field=f"{loc}.timing_acc",
                    allowed=f"procTime + delays leaving room for minGap = "
                            f"{self.cps.network.min_gap}")
            j = jit_t[k]
            prev = ideal + (j if j > lo else lo)
            self._push(prev, _SEND, (loc, m, k, ref, None))
        st.busy_until = prev
        st.pending = len(outs)

    def _device_receive(self, loc: Loc, agent: DeviceAgent, e: Event) -> None:
        if not agent.drives:
            return
        spec = agent.spec
        st = self._locs[loc]
        starts = getattr(spec, "starts_phase", None)
        if starts is not None and not starts(st.events):
            return  # the spec ignores this command (e.g. a repeat of the one in force)
        if hasattr(spec, "setpoint") and hasattr(spec, "rel_error"):
            self._follow_setpoint(loc, agent, e)   # a rate-limited motor (RateLimitedActuator)
            return
        names = list(agent.drives)
        before = [self._signals[agent.drives[s]](e.time) for s in names]
        phases_for = getattr(spec, "phases_for", None)
        phases: dict[str, EnvelopePhase]
        if phases_for is not None and hasattr(spec, "signals"):
            order = list(spec.signals)
            vals = [before[names.index(s)] if s in names else Q(0) for s in order]
            phases = phases_for(e.time, None, e.message.payload, vals)
        else:
            env = spec.envelope(st.events)
            phases = {s: env[s].phases[-1] for s in names if s in env and env[s].phases}
        changed = False
        for s in names:
            if s not in phases:
                continue
            ph = phases[s]
            if ph.start.lo != e.time:
                continue  # the event did not start a phase of this signal (e.g. another topic)
            model_sig = agent.drives[s]
            b = self._signals[model_sig](e.time)
            tail = self.plant.actuate((loc, s, e.index), model_sig, ph, b)
            if tail(e.time) != b:
                raise SpecError(f"plant {self.plant.name} broke continuity of {model_sig} at "
                                f"{e.time}", field="plant", allowed="f(tm) = value before")
            self._signals[model_sig] = self._signals[model_sig].restricted_after(e.time, tail)
            changed = True
        if changed and self._emitters:
            self._physics_version += 1
            for em in self._emitters:
                self._plan(em, e.time)

    def _follow_setpoint(self, loc: Loc, agent: DeviceAgent, e: Event) -> None:
        """A rate-limited motor: each driven signal is ``λ·g`` with ``g`` the spec's exact
        setpoint under the commands so far and ``λ`` in ``[1 − rel_error, 1 + rel_error]``,
        chosen once per signal by the plant (``"scale"``; 1 unless the signal starts at 0, so
        the signal stays continuous)."""
        spec: Any = agent.spec
        st = self._locs[loc]
        changed = False
        for i, s in enumerate(spec.signals):
            if s not in agent.drives:
                continue
            model_sig = agent.drives[s]
            lam = self._scales.get((loc, s))
            if lam is None:
                lam = Q(1)
                if spec.initial_values[i] == 0 and spec.rel_error > 0:
                    lam = self.plant.choose_time("scale", (loc, s), 1 - spec.rel_error,
                                                 1 + spec.rel_error)
                self._scales[(loc, s)] = lam
            tail = spec.setpoint(st.events, i).scale(lam)
            b = self._signals[model_sig](e.time)
            if tail(e.time) != b:
                raise SpecError(f"rate-limited motor {loc!r}: {model_sig} would jump at "
                                f"{e.time} from {b} to {tail(e.time)}", field=f"{loc}.spec",
                                allowed="initial values matching the physical model's")
            self._signals[model_sig] = self._signals[model_sig].restricted_after(e.time, tail)
            changed = True
        if changed and self._emitters:
            self._physics_version += 1
            for em in self._emitters:
                self._plan(em, e.time)

    def _do_send(self, time: int,
                 data: tuple[Loc, Message, int, EventRef | None, int | None]) -> None:
        loc, msg, k, cause, token = data
        st = self._locs[loc]
        if token is not None and token != st.send_token:
            return   # moved earlier by _keep_receivable
        e = self._record(loc, time, EventKind.SEND, msg, k, cause)
        if st.pending:
            st.pending -= 1
            if st.pending == 0:
                st.busy_until = None
                st.busy_lo = None
        self._broadcast(e, time)

    # -- sensors -----------------------------------------------------------------------------
    def _view(self, loc: Loc) -> Any:
        cached = self._views.get(loc)
        if cached is not None and cached[0] == self._physics_version:
            return cached[1]
        if self._physics_cache is None or self._physics_cache[0] != self._physics_version:
            assert self.cps.physics is not None
            self._physics_cache = (self._physics_version,
                                   self.cps.physics.assemble(self._signals))
        view = self._emitters[loc][0].view(self._physics_cache[1])
        self._views[loc] = (self._physics_version, view)
        return view

    def _plan(self, loc: Loc, after: Fraction) -> None:
        """(Re)plan ``loc``'s next send from the physics as planned now; nothing is placed at or
        before ``after`` (seconds)."""
        _, model = self._emitters[loc]
        sends = self._sends[loc]
        w = model.next_send(self._view(loc), sends, after)
        old = self._plans.get(loc)
        if w is None:
            self._plans[loc] = None
            return
        if old is not None and _same_window(old.window, w):
            return
        n = len(sends)
        # the admissible part: after `after` (open), minGap after the location's last event
        earliest = self._fr(self._earliest_at(loc))
        lo, lo_open = w.lo, w.lo_open
        for c, c_open in ((after, True), (earliest, False)):
            if c > lo or (c == lo and c_open):
                lo, lo_open = c, c_open
        hi, hi_open = w.hi, w.hi_open
        if interval_empty(lo, hi, lo_open, hi_open):
            raise InfeasibleRun(f"sensor {loc!r}: send {n} must be in {w} but not before "
                                f"{earliest} (minGap) or at/before {after}", field=f"{loc}",
                                allowed=f"a window reaching past {max(earliest, after)}")
        t = self.plant.choose_time("emission", (loc, n), lo, hi, lo_open, hi_open)
        if not in_interval(t, lo, hi, lo_open, hi_open):
            raise SpecError(f"plant {self.plant.name} chose send time {t} outside the window "
                            f"of sensor {loc!r}", field="plant", allowed=str(w))
        self._token += 1
        tt = self._tk(t)
        if self._horizon_t is not None and tt > self._horizon_t:
            self._plans[loc] = _Plan(w, None, self._token)
            return
        self._plans[loc] = _Plan(w, tt, self._token)
        self._push(tt, _EMIT, (loc, self._token))

    def _do_emit(self, time: int, data: tuple[Loc, int]) -> None:
        loc, token = data
        plan = self._plans.get(loc)
        if plan is None or plan.token != token:
            return  # superseded by a re-plan
        e_time = self._fr(time)
        earliest = self._earliest_at(loc)
        if time < earliest:
            raise InfeasibleRun(f"sensor {loc!r}: planned send at {e_time} is closer than "
                                f"minGap to its previous event", field=f"{loc}",
                                allowed=f">= {self._fr(earliest)}")
        sends = self._sends[loc]
        e = self._record(loc, time, EventKind.SEND, plan.window.message_at(e_time), len(sends),
                         None)
        sends.append(e.time)
        self._plans[loc] = None
        self._broadcast(e, time)
        self._plan(loc, e.time)

    # -- driver ------------------------------------------------------------------------------
    def run(self) -> Execution:
        """Run to quiescence (or ``until``) and return the execution."""
        cps = self.cps
        self._heap = []
        self._channels = {}
        self._locs = {loc: _Loc() for loc in cps.agents}
        self._ext_last = {}
        self._plans = {}
        self._scales = {}
        self._L = self._initial_base()
        self._retick()
        self._seq = 0
        self._count = 0
        self._token = 0
        self._sent_on: dict[tuple[Loc, Loc], int] = {}
        self._subs: dict[Any, list[Loc]] = {}
        self._bounds: dict[tuple[Loc, Loc], Any] = {}
        self._neg_acc: dict[Loc, Fraction] = {}
        self._pending_send: dict[Loc, tuple[Loc, Message, int, EventRef | None]] = {}
        init = cps.physics.initial_signals() if cps.physics is not None else {}
        self._signals: dict[str, PiecewisePolynomial] = {
            n: PiecewisePolynomial.constant(v) for n, v in init.items()}
        self._physics_version = 0
        self._physics_cache = None
        self._views: dict[Loc, tuple[int, Any]] = {}
        self._sends: dict[Loc, list[Fraction]] = {loc: [] for loc in self._emitters}
        for loc, a in cps.agents.items():
            if isinstance(a, SoftwareAgent):
                self._locs[loc].state = a.initial_state
            elif isinstance(a, ExternalAgent):
                for i, s in enumerate(a.sends):
                    t = self.plant.choose_time("external", (loc, i), s.window.lo, s.window.hi)
                    self._push(self._tk(t), _EXT, (loc, i))
        for loc in self._emitters:
            self._plan(loc, Q(0))
        heap = self._heap
        pop = heapq.heappop
        while self._heap:
            if heap is not self._heap:
                heap = self._heap   # rebuilt by a rescale
            time, kind, _, data = pop(heap)
            if self._until_t is not None and time > self._until_t:
                break
            if kind == _RECV:
                self._do_recv(time, data)
            elif kind == _SEND:
                self._do_send(time, data)
            elif kind == _EMIT:
                self._do_emit(time, data)
            else:
                self._do_ext(time, data)
        trace = Trace(e for st in self._locs.values() for e in st.events)
        physics = cps.physics.assemble(self._signals) if cps.physics is not None else None
        return Execution(physics, trace)

    def _do_ext(self, time: int, data: tuple[Loc, int]) -> None:
        loc, i = data
        ag = self.cps.agents[loc]
        assert isinstance(ag, ExternalAgent)
        last = self._ext_last.get(loc)
        if last is not None and time < last + self._gap:
            raise InfeasibleRun(f"external agent {loc!r}: sends {i - 1} and {i} are closer than "
                                f"minGap", field=f"{loc}.sends[{i}]",
                                allowed=f">= {self._fr(last + self._gap)}")
        self._ext_last[loc] = time
        e = self._record(loc, time, EventKind.SEND, ag.sends[i].message, i, None)
        self._broadcast(e, time)


def simulate(cps: CPS, plant: Plant | str = "nominal", *, seed: int | None = None,
             until: Fraction | None = None, horizon: Fraction | None = None) -> Execution:
    """One simulated execution of ``cps`` (see :class:`Simulator`)."""
    return Simulator(cps, plant, seed=seed, until=until, horizon=horizon).run()


def simulate_many(cps: CPS, plant: str, seeds: Iterable[int], *,
                  measure: Callable[[Execution], Any] | None = None,
                  until: Fraction | None = None, horizon: Fraction | None = None,
                  **plant_options: Any) -> list[Any]:
    """One execution per seed, each with a fresh plant ``make_plant(plant, seed=s,
    **plant_options)`` — reproducible and independent of how the seeds are split, so a campaign
    is chunkable (``seeds=range(a, b)`` per worker, results concatenated in seed order).

    ``measure`` maps each execution to what is kept (e.g. a final position, or
    ``lambda ex: cps.check(ex).ok``), so a worker returns small results; without it the
    executions themselves are returned.
    """
    out: list[Any] = []
    for s in seeds:
        ex = Simulator(cps, make_plant(plant, seed=s, **plant_options), until=until,
                       horizon=horizon).run()
        out.append(ex if measure is None else measure(ex))
    return out
