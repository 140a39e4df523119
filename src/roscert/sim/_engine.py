"""The discrete-event simulator: runs any :class:`roscert.cps.CPS` and produces an
:class:`roscert.cps.Execution` that satisfies its axioms and specs (a **checked** run once
``CPS.check`` agrees; never a proof).

Semantics realised (spec §1.4–§1.7), with every time an exact ``Fraction``:

* software agents run their real handlers, state threaded; a receive at ``t`` produces the block
  of sends ``t + procTime + Σ_{j≤i} d_j + jitter_i`` with ``|jitter_i| ≤ timingAcc``
  (``SwSemantics``), and no receive is started while the block is pending — a message that
  arrives meanwhile waits, the wait counted as delivery delay (spec §1.6);
* every send is delivered to every subscriber (multicast is permitted) after a delay inside
  ``accDelDelay`` of the link, first-in first-out per link (``EOReliableDelivery``);
* events at one location are at least ``minGap`` apart and all happen after ``minGap``
  (``eventSpacing``); the simulator postpones a receive to keep this, and raises
  :class:`InfeasibleRun` when the spec's bounds leave no room;
* devices: every command starts a ``changesTo`` phase per actuated signal (from the device's
  envelope); the plant picks the signal within it; physics is assembled from the signals.
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from roscert.agents import EnvelopePhase, SoftwareAgent
from roscert.cps import CPS, DeviceAgent, Execution, ExternalAgent
from roscert.errors import InputError, SpecError
from roscert.loe import Event, EventKind, EventRef, Loc, Message, Trace
from roscert.physics import PiecewisePolynomial
from roscert.sim._plants import Plant, make_plant

Q = Fraction

_EXT, _SEND, _RECV = 0, 1, 2


class InfeasibleRun(SpecError):
    """The CPS's timing bounds leave no admissible time for an event (e.g. a message cannot be
    delivered within ``accDelDelay`` because its receiver is busy, or ``procTime + timingAcc <
    minGap``). The message names the location and the bound."""


@dataclass
class _Loc:
    events: list[Event] = field(default_factory=list)
    state: Any = None
    busy_until: Fraction | None = None   # time of the last pending send of a block
    pending: int = 0


@dataclass
class _InFlight:
    send: Event
    arrival: Fraction
    latest: Fraction
    latest_open: bool


class Simulator:
    """Simulate ``cps`` with ``plant`` (a :class:`Plant` or a registered name).

    ``until`` (seconds) stops the run at that time (the execution is then a prefix, and in-flight
    messages are missing from it); ``max_events`` guards against runaway systems.
    """

    def __init__(self, cps: CPS, plant: Plant | str = "nominal", *, seed: int | None = None,
                 until: Fraction | None = None, max_events: int = 10**7) -> None:
        self.cps = cps
        self.plant: Plant = make_plant(plant, seed=seed) if isinstance(plant, str) else plant
        self.until = until
        self.max_events = max_events
        for loc, a in cps.agents.items():
            if isinstance(a, DeviceAgent) and a.publishes:
                raise SpecError(f"device {loc!r} publishes {[t.name for t in a.publishes]}; the "
                                f"simulator runs actuator devices only (sensor devices would need "
                                f"an emission model)", field=f"{loc}.publishes", allowed="()")

    # -- bookkeeping -------------------------------------------------------------------------
    def _push(self, time: Fraction, kind: int, data: Any) -> None:
        self._seq += 1
        heapq.heappush(self._heap, (time, kind, self._seq, data))

    def _record(self, loc: Loc, time: Fraction, kind: EventKind, msg: Message,
                start_index: int | None, cause: EventRef | None) -> Event:
        st = self._locs[loc]
        e = Event(loc, len(st.events), time, kind, msg, start_index, cause)
        st.events.append(e)
        self._count += 1
        if self._count > self.max_events:
            raise InputError(f"more than {self.max_events} events", field="max_events",
                             allowed="raise max_events or set until")
        return e

    def _earliest_at(self, loc: Loc) -> Fraction:
        """The earliest time a new event may happen at ``loc`` (``eventSpacing``)."""
        st = self._locs[loc]
        gap = self.cps.network.min_gap
        t = st.events[-1].time + gap if st.events else gap
        if st.busy_until is not None:
            t = max(t, st.busy_until + gap)
        return t

    # -- event handlers ----------------------------------------------------------------------
    def _broadcast(self, e: Event) -> None:
        """Put ``e``'s message in flight to every subscriber (other than the sender)."""
        for r in self.cps.subscribers(e.message.topic):
            if r == e.loc:
                continue
            b = self.cps.network.bounds(e.loc, r)
            n = self._sent_on[(e.loc, r)]
            self._sent_on[(e.loc, r)] = n + 1
            d = self.plant.choose_time("delivery", (e.loc, r, n), b.lo, b.hi, b.lo_open,
                                       b.hi_open)
            if not b.contains(d):
                raise SpecError(f"plant {self.plant.name} chose delay {d} outside {b}",
                                field="plant", allowed=str(b))
            fl = _InFlight(e, e.time + d, e.time + b.hi, b.hi_open)
            ch = self._channels.setdefault((e.loc, r), deque())
            ch.append(fl)
            if len(ch) == 1:
                self._push(fl.arrival, _RECV, (e.loc, r))

    def _do_recv(self, time: Fraction, link: tuple[Loc, Loc]) -> None:
        sender, loc = link
        fl = self._channels[link][0]
        t = max(time, self._earliest_at(loc))
        if t > time:
            if t > fl.latest or (fl.latest_open and t == fl.latest):
                raise InfeasibleRun(
                    f"message {fl.send.message.topic.name} from {sender!r} (sent at "
                    f"{fl.send.time}) cannot be received at {loc!r} within the delivery bound "
                    f"{self.cps.network.bounds(sender, loc)}: the location is busy or spaced by "
                    f"minGap until {t}", field=f"{loc}", allowed=f"receive by {fl.latest}")
            self._push(t, _RECV, link)  # postponed: the wait is delivery time
            return
        self._channels[link].popleft()
        if self._channels[link]:
            nxt = self._channels[link][0]
            self._push(max(nxt.arrival, t), _RECV, link)
        msg = fl.send.message
        e = self._record(loc, t, EventKind.RECEIVE, msg, None, fl.send.ref)
        agent = self.cps.agents[loc]
        if isinstance(agent, SoftwareAgent):
            self._sw_receive(loc, agent, e)
        elif isinstance(agent, DeviceAgent):
            self._device_receive(loc, agent, e)

    def _sw_receive(self, loc: Loc, agent: SoftwareAgent[Any], e: Event) -> None:
        st = self._locs[loc]
        st.state, outs = agent.step(st.state, e.message)
        if not outs:
            return
        gap = self.cps.network.min_gap
        if loc in self.cps.legacy:
            # possibleDeqSendOncePair: one send in the open window (t_recv, t_recv + procTime).
            if len(outs) != 1:
                raise SpecError(f"agent {loc!r} (legacy semantics) answered with {len(outs)} "
                                f"messages", field=f"{loc}.handler", allowed="exactly one")
            if agent.proc_time <= gap:
                raise InfeasibleRun(f"agent {loc!r}: procTime {agent.proc_time} leaves no send "
                                    f"time >= minGap = {gap} after the receive",
                                    field=f"{loc}.proc_time", allowed=f"> {gap}")
            d = self.plant.choose_time("jitter", (loc, e.index, 0), gap, agent.proc_time,
                                       False, True)
            self._push(e.time + d, _SEND, (loc, outs[0], 0, e.ref))
            st.busy_until, st.pending = e.time + d, 1
            return
        acc = agent.timing_acc
        prev = e.time
        total = Q(0)
        for k, m in enumerate(outs):
            total += m.delay
            ideal = e.time + agent.proc_time + total
            lo = max(-acc, prev + gap - ideal)
            if lo > acc:
                raise InfeasibleRun(
                    f"agent {loc!r}: send {k} of the block started at {e.time} must be within "
                    f"timingAcc = {acc} of {ideal} but also >= {prev + gap} (minGap after the "
                    f"previous event)", field=f"{loc}.timing_acc",
                    allowed=f"procTime + delays leaving room for minGap = {gap}")
            j = max(self.plant.choose_time("jitter", (loc, e.index, k), -acc, acc), lo)
            prev = ideal + j
            self._push(prev, _SEND, (loc, m, k, e.ref))
        st.busy_until = prev
        st.pending = len(outs)

    def _device_receive(self, loc: Loc, agent: DeviceAgent, e: Event) -> None:
        spec = agent.spec
        st = self._locs[loc]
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
            phases = {s: env[s].phases[-1] for s in names if env[s].phases}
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

    def _do_send(self, time: Fraction, data: tuple[Loc, Message, int, EventRef | None]) -> None:
        loc, msg, k, cause = data
        e = self._record(loc, time, EventKind.SEND, msg, k, cause)
        st = self._locs[loc]
        if st.pending:
            st.pending -= 1
            if st.pending == 0:
                st.busy_until = None
        self._broadcast(e)

    # -- driver ------------------------------------------------------------------------------
    def run(self) -> Execution:
        """Run to quiescence (or ``until``) and return the execution."""
        cps = self.cps
        self._heap: list[tuple[Fraction, int, int, Any]] = []
        self._seq = 0
        self._count = 0
        self._locs: dict[Loc, _Loc] = {loc: _Loc() for loc in cps.agents}
        self._channels: dict[tuple[Loc, Loc], deque[_InFlight]] = {}
        self._sent_on: dict[tuple[Loc, Loc], int] = {
            (a, b): 0 for a in cps.agents for b in cps.agents}
        init = cps.physics.initial_signals() if cps.physics is not None else {}
        self._signals: dict[str, PiecewisePolynomial] = {
            n: PiecewisePolynomial.constant(v) for n, v in init.items()}
        for loc, a in cps.agents.items():
            if isinstance(a, SoftwareAgent):
                self._locs[loc].state = a.initial_state
            elif isinstance(a, ExternalAgent):
                for i, s in enumerate(a.sends):
                    t = self.plant.choose_time("external", (loc, i), s.window.lo, s.window.hi)
                    self._push(t, _EXT, (loc, i))
        ext_last: dict[Loc, Fraction] = {}
        while self._heap:
            time, kind, _, data = heapq.heappop(self._heap)
            if self.until is not None and time > self.until:
                break
            if kind == _RECV:
                self._do_recv(time, data)
            elif kind == _SEND:
                self._do_send(time, data)
            else:
                loc, i = data
                ag = cps.agents[loc]
                assert isinstance(ag, ExternalAgent)
                if loc in ext_last and time < ext_last[loc] + cps.network.min_gap:
                    raise InfeasibleRun(f"external agent {loc!r}: sends {i - 1} and {i} are "
                                        f"closer than minGap", field=f"{loc}.sends[{i}]",
                                        allowed=f">= {ext_last[loc] + cps.network.min_gap}")
                ext_last[loc] = time
                e = self._record(loc, time, EventKind.SEND, ag.sends[i].message, i, None)
                self._broadcast(e)
        trace = Trace(e for st in self._locs.values() for e in st.events)
        physics = cps.physics.assemble(self._signals) if cps.physics is not None else None
        return Execution(physics, trace)


def simulate(cps: CPS, plant: Plant | str = "nominal", *, seed: int | None = None,
             until: Fraction | None = None) -> Execution:
    """One simulated execution of ``cps`` (see :class:`Simulator`)."""
    return Simulator(cps, plant, seed=seed, until=until).run()


def simulate_many(cps: CPS, plant: str, seeds: Sequence[int]) -> list[Execution]:
    """One execution per seed with a fresh plant each (reproducible)."""
    return [Simulator(cps, plant, seed=s).run() for s in seeds]

