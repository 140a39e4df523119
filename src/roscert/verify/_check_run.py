"""Check one concrete run against a CPS's specs: the **checked** label of design §3.

This is not part of the kernel and proves nothing: it decides, for one recorded trace (from the
simulator, a live ROS run or a bag — the same :class:`~roscert.loe.Trace`), whether the run
satisfied the assumptions a certificate is conditioned on, naming each one that broke, the events
concerned and by how much. All arithmetic is exact (``Fraction``); decimals appear only in the
printed reasons.

:func:`check_cps_run` runs the trace-level checks of a :class:`~roscert.cps.CPS`:

* per software agent (ROSCoq ``SwSemantics``, spec §1.6), split so that each failure is named by
  the clause it breaks: ``handlerOutput`` — every block's sends are exactly what the agent's
  handler computes for the recorded input (state threaded, header delays included);
  ``timingAcc`` — every send is within ``timingAcc`` of ``t_recv + procTime + Σ_{j≤i} d_j``, with
  the excess; ``SwSemantics`` — everything else of the spec (block structure, start indices,
  cause links, the first event not a send), i.e. :func:`~roscert.agents.check_sw_semantics`
  violations not already reported under the first two;
* ``accDelDelay`` — every receive whose send is recorded has its delivery delay inside the
  link's :class:`~roscert.cps.DelayBounds` (spec §1.7), with the excess; receives from a location
  outside the trace (an outside peer such as ``rostopic pub``) cannot be checked and are counted;
* ``EOReliableDelivery`` — the delivery model without the delay bound (``recvSend`` pairing,
  ``eventualDelivery``, ``noSpamRecv``, FIFO, no duplicates);
* ``eventAxioms`` — the corrected event axioms with the network's ``minGap`` (spec §1.4);
* external agents that appear in the trace — their own spec.

Device (hardware) agents relate the physics to the trace and need the physical signals, which a
recorded run only samples; a robot's checker adds its own sampled check (e.g. the iCreate's
``HwAgent`` on odometry) and its property.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from roscert.agents import SoftwareAgent, check_sw_semantics
from roscert.cps import CPS, DelayBounds, ExternalAgent
from roscert.loe import (
    Event,
    EventRef,
    Loc,
    Message,
    Trace,
    check_event_axioms,
    check_reliable_delivery,
)
from roscert.verify._format import q_str

__all__ = [
    "CheckResult",
    "Finding",
    "RunCheck",
    "check_cps_run",
    "check_delivery_delays",
    "check_delivery_structure",
    "check_handler_outputs",
    "check_run_axioms",
    "check_send_timing",
    "check_sw_structure",
    "q_decimal",
]


def q_decimal(q: Fraction | int, digits: int = 6) -> str:
    """``q`` as a decimal rounded to the nearest ``digits`` places (for messages only)."""
    scale = 10**digits
    n = round(Fraction(q) * scale)
    sign = "-" if n < 0 else ""
    whole, frac = divmod(abs(n), scale)
    return f"{sign}{whole}.{frac:0{digits}d}" if digits else f"{sign}{whole}"


def _ref(r: EventRef) -> str:
    return f"{r.loc}#{r.index}"


def _payload(p: Any) -> str:
    """A payload in short exact form: ``Polar2D(1/10, 0)`` rather than its ``repr``."""
    if isinstance(p, Fraction):
        return q_str(p)
    if dataclasses.is_dataclass(p) and not isinstance(p, type):
        inner = ", ".join(_payload(getattr(p, f.name)) for f in dataclasses.fields(p))
        return f"{type(p).__name__}({inner})"
    return repr(p)


def _msg(m: Message) -> str:
    return f"{m.topic.name}:{_payload(m.payload)} after {q_str(m.delay)} s"


@dataclass(frozen=True)
class Finding:
    """One way a run broke a check: the ``events`` concerned (empty for a non-event item such as
    an odometry sample or a hash), ``reason`` in words, and ``excess`` — how far beyond the bound,
    in the check's ``unit`` (e.g. seconds), when the check has a numeric bound."""

    events: tuple[EventRef, ...]
    reason: str
    excess: Fraction | None = None
    unit: str = ""

    def __str__(self) -> str:
        evs = ", ".join(_ref(r) for r in self.events)
        return f"[{evs}] {self.reason}" if evs else self.reason

    def to_json(self) -> dict[str, Any]:
        return {"events": [[r.loc, r.index] for r in self.events], "reason": self.reason,
                "excess": None if self.excess is None else q_str(self.excess),
                "unit": self.unit}


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one named check (an assumption, an axiom set or the property):
    ``statement`` says what was required (with its bound), ``checked`` how many items were
    judged, ``findings`` what broke (none: the check passed), ``notes`` what is worth knowing
    but not a failure (e.g. receives that could not be judged, the worst margin)."""

    name: str
    statement: str
    checked: int
    findings: tuple[Finding, ...] = ()
    notes: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        return not self.findings

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "passed": self.passed, "statement": self.statement,
                "checked": self.checked, "findings": [f.to_json() for f in self.findings],
                "notes": list(self.notes)}


@dataclass(frozen=True)
class RunCheck:
    """The verdict on one run: ``label`` is ``"checked"`` when every check passed (design §3: a
    concrete run satisfied the specs and the property), else ``"failed"``; ``subject`` names the
    run and the certificate, ``results`` are the checks in order."""

    subject: str
    results: tuple[CheckResult, ...]
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return "checked" if all(r.passed for r in self.results) else "failed"

    @property
    def failed(self) -> tuple[CheckResult, ...]:
        return tuple(r for r in self.results if not r.passed)

    def result(self, name: str) -> CheckResult:
        """The check called ``name`` (a ``KeyError`` if there is none)."""
        for r in self.results:
            if r.name == name:
                return r
        raise KeyError(name)

    def to_json(self) -> dict[str, Any]:
        return {"label": self.label, "subject": self.subject,
                "failed": [r.name for r in self.failed], "info": dict(self.info),
                "checks": [r.to_json() for r in self.results]}

    def text(self, max_report: int = 10) -> str:
        """One line per check (``ok`` / ``FAILED``), up to ``max_report`` findings under each
        failed one, and the label last."""
        width = max((len(r.name) for r in self.results), default=0)
        lines = [self.subject]
        for r in self.results:
            lines.append(f"  {r.name:<{width}}  {'ok' if r.passed else 'FAILED':<6}  "
                         f"{r.statement} ({r.checked} checked)")
            for note in r.notes:
                lines.append(f"  {'':<{width}}          note: {note}")
            for f in r.findings[:max_report]:
                lines.append(f"  {'':<{width}}          - {f}")
            if len(r.findings) > max_report:
                lines.append(f"  {'':<{width}}          … and {len(r.findings) - max_report} "
                             "more")
        if self.label == "checked":
            lines.append("checked: the run satisfied every assumption and the property")
        else:
            lines.append("failed: " + ", ".join(r.name for r in self.failed))
        return "\n".join(lines)


def _blocks(events: Sequence[Event]) -> list[tuple[Event | None, list[Event]]]:
    """The local trace cut into ``(receive, sends that follow it)``; sends before the first
    receive form a block with receive ``None``."""
    out: list[tuple[Event | None, list[Event]]] = []
    for e in events:
        if e.is_receive:
            out.append((e, []))
        elif out:
            out[-1][1].append(e)
        else:
            out.append((None, [e]))
    return out


def check_handler_outputs(agent: SoftwareAgent[Any], trace: Trace, loc: Loc, *,
                          name: str = "handlerOutput") -> CheckResult:
    """Re-run ``agent``'s handler on every receive at ``loc`` (state threaded from
    ``initial_state``) and compare its output with the sends that follow, message by message
    (topic, payload and header delay): ROSCoq ``procOutMsgs`` and clause 3 of
    ``possibleDeqSendOncePair2``."""
    state = agent.initial_state
    findings: list[Finding] = []
    n = 0
    for recv, sends in _blocks(trace.at(loc)):
        if recv is None:
            continue  # a send without a receive is a structure violation (SwSemantics)
        state, outs = agent.step(state, recv.message)
        for i in range(max(len(outs), len(sends))):
            n += 1
            if i >= len(sends):
                findings.append(Finding((recv.ref,), f"the handler's output {i} "
                                        f"({_msg(outs[i])}) for the receive at "
                                        f"{q_decimal(recv.time)} s is never sent"))
            elif i >= len(outs):
                findings.append(Finding((recv.ref, sends[i].ref),
                                        f"sent {_msg(sends[i].message)}, but the handler "
                                        f"outputs only {len(outs)} message(s)"))
            elif sends[i].message != outs[i]:
                findings.append(Finding((recv.ref, sends[i].ref),
                                        f"sent {_msg(sends[i].message)}; the certified handler "
                                        f"computes {_msg(outs[i])} for the recorded input "
                                        f"{_payload(recv.message.payload)}"))
    return CheckResult(name, f"{loc}'s sends equal its handler's output for each recorded "
                             "input", n, tuple(findings))


def check_send_timing(agent: SoftwareAgent[Any], trace: Trace, loc: Loc, *,
                      name: str = "timingAcc") -> CheckResult:
    """Every send of block ``receive r, send_0, …`` at ``loc`` happens within ``timingAcc`` of
    ``t_r + procTime + Σ_{j≤i} d_j`` (``d_j`` the recorded header delays; spec §1.6 clause 4,
    errors do not accumulate). A finding's ``excess`` is ``|error| − timingAcc`` seconds."""
    P, A = agent.proc_time, agent.timing_acc
    findings: list[Finding] = []
    n = 0
    worst = Fraction(0)
    for recv, sends in _blocks(trace.at(loc)):
        if recv is None:
            continue
        acc = Fraction(0)
        for s in sends:
            acc += s.message.delay
            err = s.time - (recv.time + P + acc)
            n += 1
            worst = max(worst, abs(err))
            if abs(err) > A:
                findings.append(Finding(
                    (recv.ref, s.ref),
                    f"sent {q_decimal(abs(err) * 1000, 3)} ms {'late' if err > 0 else 'early'} "
                    f"(at {q_decimal(s.time)} s, due t_recv + procTime + Σd = "
                    f"{q_decimal(recv.time + P + acc)} s), beyond ±{q_decimal(A * 1000, 3)} ms by "
                    f"{q_decimal((abs(err) - A) * 1000, 3)} ms", abs(err) - A, "s"))
    notes = (f"worst |send time error| {q_decimal(worst * 1000, 3)} ms",) if n else ()
    return CheckResult(name, f"{loc}'s sends within ±{q_str(A)} s of t_recv + procTime "
                             f"({q_str(P)} s) + Σ delays", n, tuple(findings), notes)


def check_sw_structure(agent: SoftwareAgent[Any], trace: Trace, loc: Loc, *,
                       reported: Iterable[Finding] = (), name: str = "SwSemantics"
                       ) -> CheckResult:
    """ROSCoq ``SwSemantics`` (:func:`~roscert.agents.check_sw_semantics`) on ``loc``'s local
    trace; violations on the same events as a finding in ``reported`` (the output and timing
    clauses, already named) are not repeated."""
    seen = {f.events for f in reported}
    vs = check_sw_semantics(agent, trace.at(loc), loc)
    findings = tuple(Finding(v.events, v.reason) for v in vs if v.events not in seen)
    return CheckResult(name, f"{loc}: blocks receive, send_0..send_k-1 with start indices and "
                             "cause links (spec §1.6)", len(trace.at(loc)), findings)


def check_delivery_delays(trace: Trace, bounds: Callable[[Loc, Loc], DelayBounds[Fraction]], *,
                          name: str = "accDelDelay") -> CheckResult:
    """Every receive whose delivering send is recorded (``Event.cause``) has delay
    ``t_recv − t_send`` inside ``bounds(sender, receiver)`` (the CPS's
    :meth:`~roscert.cps.NetworkModel.bounds`); a finding's ``excess`` is how far
    outside, seconds. Receives without a recorded send are counted in a note."""
    findings: list[Finding] = []
    n = unknown = 0
    lo_d: Fraction | None = None
    hi_d: Fraction | None = None
    for r in trace:
        if not r.is_receive:
            continue
        s = trace.get(r.cause) if r.cause is not None else None
        if s is None or not s.is_send:
            unknown += 1    # pairing itself is EOReliableDelivery's concern
            continue
        n += 1
        d = r.time - s.time
        lo_d = d if lo_d is None else min(lo_d, d)
        hi_d = d if hi_d is None else max(hi_d, d)
        b = bounds(s.loc, r.loc)
        if b.contains(d):
            continue
        excess = (b.lo - d) if d <= b.lo else d - b.hi
        side = "below" if d <= b.lo else "above"
        findings.append(Finding((s.ref, r.ref),
                                f"delivery delay {q_decimal(d * 1000, 3)} ms from {s.loc} to "
                                f"{r.loc} is outside {_bounds_text(b)}: {side} it by "
                                f"{q_decimal(excess * 1000, 3)} ms", excess, "s"))
    notes: list[str] = []
    if lo_d is not None and hi_d is not None:
        notes.append(f"delays {q_decimal(lo_d * 1000, 3)}–{q_decimal(hi_d * 1000, 3)} ms")
    if unknown:
        notes.append(f"{unknown} receive(s) without a recorded send (from outside the trace) "
                     "not judged")
    return CheckResult(name, "every recorded delivery delay within the network's bound", n,
                       tuple(findings), tuple(notes))


def _bounds_text(b: DelayBounds[Fraction]) -> str:
    lo = f"{'(' if b.lo_open else '['}{q_decimal(b.lo * 1000, 3)}"
    hi = f"{q_decimal(b.hi * 1000, 3)}{')' if b.hi_open else ']'}"
    return f"{lo}, {hi} ms"


def check_delivery_structure(cps: CPS, trace: Trace, *, grace: Fraction | None = None,
                             name: str = "EOReliableDelivery") -> CheckResult:
    """``EOReliableDelivery`` (spec §1.7) apart from the delay bound (judged with amounts by
    :func:`check_delivery_delays`). A receive with no recorded send on a topic that no location
    *in the trace* publishes came from outside the trace (e.g. the user's goal from ``rostopic
    pub``): it is noted, not failed. ``grace`` excuses sends in the trace's last seconds."""
    info = {loc: cps.topic_info(loc) for loc in cps.agents}
    present = {loc for loc in trace.locations if trace.at(loc)}
    published = {t for loc in present if loc in info for t in info[loc].published}
    vs = check_reliable_delivery(trace, info, lambda _s, _r, _d: True, grace=grace)
    findings: list[Finding] = []
    outside = 0
    for v in vs:
        if v.axiom == "recvSend" and len(v.events) == 1:
            r = trace.get(v.events[0])
            if r is not None and r.cause is None and r.message.topic not in published:
                outside += 1
                continue
        findings.append(Finding(v.events, f"{v.axiom}: {v.reason}"))
    notes = (f"{outside} receive(s) from a location outside the trace",) if outside else ()
    return CheckResult(name, "recvSend, eventualDelivery, noSpamRecv, FIFO, no duplicates",
                       sum(1 for _ in trace), tuple(findings), notes)


def check_run_axioms(trace: Trace, min_gap: Fraction, *, name: str = "eventAxioms"
                     ) -> CheckResult:
    """The corrected event axioms (:func:`~roscert.loe.check_event_axioms`, spec §1.4)."""
    vs = check_event_axioms(trace, min_gap)
    return CheckResult(name, f"the corrected event axioms with minGap = {q_str(min_gap)} s",
                       len(trace), tuple(Finding(v.events, f"{v.axiom}: {v.reason}")
                                         for v in vs))


def check_cps_run(cps: CPS, trace: Trace, *, grace: Fraction | None = None,
                  timing_name: str = "timingAcc") -> list[CheckResult]:
    """All trace-level checks of ``cps`` on ``trace`` (module notes), in the order: each
    software agent's ``handlerOutput``, ``timingAcc`` (named ``timing_name``, e.g. the iCreate's
    ``sendTimeAcc``) and ``SwSemantics``; ``accDelDelay``; ``EOReliableDelivery`` (if the network
    is reliable); ``eventAxioms``; each external agent present in the trace (``agent:LOC``)."""
    out: list[CheckResult] = []
    for loc, a in cps.agents.items():
        if isinstance(a, SoftwareAgent):
            ho = check_handler_outputs(a, trace, loc)
            st = check_send_timing(a, trace, loc, name=timing_name)
            out += [ho, st, check_sw_structure(a, trace, loc,
                                               reported=(*ho.findings, *st.findings))]
    out.append(check_delivery_delays(trace, cps.network.bounds))
    if cps.network.reliable:
        out.append(check_delivery_structure(cps, trace, grace=grace))
    out.append(check_run_axioms(trace, cps.network.min_gap))
    for loc, a in cps.agents.items():
        if isinstance(a, ExternalAgent) and trace.at(loc):
            vs = a.check(trace.at(loc))
            out.append(CheckResult(f"agent:{loc}", f"{loc} sends exactly its listed messages",
                                   len(trace.at(loc)),
                                   tuple(Finding(v.events, f"{v.axiom}: {v.reason}")
                                         for v in vs)))
    return out
