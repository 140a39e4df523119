"""Checks of a user's CPS that need no verifier: run once at the public boundary, before any
proof starts (design §6, Hypothesis' eager validation), so that bad input gets one clear error
naming the agent, topic or field.

* :func:`validate` — the wiring again (every agent's topics declared, every topic written and
  read: the same rules as :meth:`CPSBuilder.build`, for a :class:`CPS` however it was made),
  every device's envelope computable, and the **conflicts** that leave no execution at all
  (returned, not raised: a CPS whose specs admit no execution is *vacuous*, findings.md);
* :func:`check_device_commands` — a device's envelope for the commands it will actually receive
  (an empty one — e.g. a negative accuracy, or a jump a continuous signal cannot make — is a
  :class:`~roscert.errors.SpecError` naming the device and the command);
* :func:`jump_conflicts` — the same for commands every execution delivers: a jump is a
  :class:`Conflict` (no execution), not bad input;
* :func:`check_output_timing` — a software agent's output block against ``minGap``.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert.agents import QInterval, SoftwareAgent
from roscert.cps._parts import DeviceAgent
from roscert.cps._system import CPS, CPSBuilder
from roscert.errors import RoscertError, SpecError
from roscert.loe import Event, EventKind, Loc, Message

Q = Fraction


@dataclass(frozen=True)
class Conflict:
    """Specs that together admit no execution: ``specs`` names each (e.g.
    ``"MOTOR: VelocityActuator.initial_values"``, ``"physics: initial_signals"``), ``reason``
    says why in plain words, ``smt`` states the specs' constraints at the conflict as SMT-LIB
    (QF_LRA declarations and assertions): its ``unsat``, given by the kernel's
    :func:`roscert.verify.prove_spec_conflict`, is what makes the system **vacuous**."""

    specs: tuple[str, ...]
    reason: str
    smt: str = ""

    def __str__(self) -> str:
        return f"{' vs '.join(self.specs)}: {self.reason}"


def validate(cps: CPS) -> list[Conflict]:
    """Validate ``cps`` (module doc). Raises :class:`~roscert.errors.SpecError` for an ill-formed
    CPS; returns the conflicts that make it vacuous (empty list: none found statically)."""
    if not isinstance(cps, CPS):
        raise SpecError(f"expected a roscert.cps.CPS, got {type(cps).__name__}", field="cps",
                        allowed="a CPS built with CPSBuilder")
    b = CPSBuilder().add_topic(*cps.topics.values())
    for loc, a in cps.agents.items():
        b.add_agent(loc, a, legacy=loc in cps.legacy)
    b.network(cps.network)
    if cps.physics is not None:
        b.physics(cps.physics, cps.physics_check)
    b.build()   # the builder's wiring rules, raising SpecError naming the agent/topic
    conflicts: list[Conflict] = []
    init = dict(cps.physics.initial_signals()) if cps.physics is not None else {}
    for loc, a in cps.agents.items():
        if not isinstance(a, DeviceAgent):
            continue
        env = _envelope(loc, a, ())
        for sig, e in env.items():
            model_sig = a.drives.get(sig)
            if model_sig is None or model_sig not in init:
                continue
            v0 = Q(init[model_sig])
            if not e.initial.contains(v0):
                conflicts.append(Conflict(
                    (f"{loc}: {type(a.spec).__name__} initial {sig} = {e.initial}",
                     f"physics: initial {model_sig} = {v0}"),
                    "the device and the physical model disagree about the value at time 0",
                    _value_at_0(v0, e.initial)))
            elif e.phases:
                ph = e.phases[0]
                if ph.reaction_time == 0 and not ph.settled_bounds().contains(v0):
                    conflicts.append(Conflict(
                        (f"{loc}: initial command {sig} -> {ph.target} ± {ph.eps} with "
                         f"reacTime 0", f"physics: initial {model_sig} = {v0}"),
                        "a continuous signal cannot jump at time 0",
                        _value_at_0(v0, ph.settled_bounds())))
    return conflicts


def _value_at_0(v0: Fraction, band: QInterval) -> str:
    """The physics' value ``v(0) = v0`` and the device's ``v(0) ∈ band`` (QF_LRA)."""
    from roscert.verify import smt_real as n

    return (f"(declare-fun v () Real)(assert (= v {n(v0)}))"
            f"(assert (<= {n(band.lo)} v))(assert (<= v {n(band.hi)}))")


def _envelope(loc: Loc, a: DeviceAgent, events: Sequence[Event]) -> Any:
    try:
        return a.spec.envelope(events)
    except RoscertError as exc:
        raise SpecError(f"device {loc!r} ({type(a.spec).__name__}) has an empty or ill-formed "
                        f"envelope: {exc}", field=f"{loc}.spec",
                        allowed="a spec whose envelope is a non-empty set of signals") from exc


def _jumps(cps: CPS, loc: Loc, commands: Sequence[Message]) -> Iterator[tuple[int, str, Any]]:
    """The envelope of device ``loc`` for ``commands`` received in this order (one second apart;
    only the order matters for emptiness), phase by phase: yields ``(i, signal, phase)`` for
    every phase that asks a continuous signal to jump (reaction time 0, current value outside
    the new band); an envelope that cannot be computed is a :class:`SpecError`."""
    a = cps.agents[loc]
    if not isinstance(a, DeviceAgent):
        raise SpecError(f"{loc!r} is not a device", field="loc", allowed="a device location")
    events = [Event(loc, i, Q(i + 1), EventKind.RECEIVE, m) for i, m in enumerate(commands)]
    for k in range(len(events) + 1):
        try:
            env = a.spec.envelope(events[:k])
        except RoscertError as exc:
            cmd = commands[k - 1].payload if k else "the initial command"
            raise SpecError(f"device {loc!r}: the envelope for command {k - 1 if k else 'init'} "
                            f"({cmd!r}) is empty or ill-formed: {exc}", field=f"{loc}.spec",
                            allowed="a non-negative accuracy and a reachable band for every "
                                    "command the controller sends") from exc
        for sig, e in env.items():
            for i, ph in enumerate(e.phases):
                if ph.reaction_time == 0 and (ph.before.hi < ph.target - ph.eps
                                              or ph.before.lo > ph.target + ph.eps):
                    yield i, sig, ph


def check_device_commands(cps: CPS, loc: Loc, commands: Sequence[Message]) -> None:
    """The envelope of device ``loc`` for ``commands`` received in this order must be non-empty:
    each phase computable, and no phase asking a continuous signal to jump (reaction time 0,
    current value outside the new band). Raises :class:`~roscert.errors.SpecError` naming the
    device, the command and the field."""
    for i, sig, ph in _jumps(cps, loc, commands):
        raise SpecError(f"device {loc!r}: command {i - 1 if i else 'init'} asks "
                        f"{sig} to jump from {ph.before} to {ph.target} ± {ph.eps} "
                        f"with reacTime 0 (signals are continuous, TContR)",
                        field=f"{loc}.reac_time", allowed="> 0 seconds")


def jump_conflicts(cps: CPS, loc: Loc, commands: Sequence[Message]) -> list[Conflict]:
    """The first command (if any) of ``commands``, all of which device ``loc`` receives in every
    execution, that asks a continuous signal to jump (reaction time 0, the value before outside
    the new band): no execution exists, a :class:`Conflict` whose ``smt`` is ``v(t_r)`` in both
    the value before (``TContR``) and the settled band. An envelope that cannot be computed is a
    :class:`~roscert.errors.SpecError`, as in :func:`check_device_commands`."""
    from roscert.verify import smt_real as n

    for i, sig, ph in _jumps(cps, loc, commands):
        a = cps.agents[loc]
        assert isinstance(a, DeviceAgent)   # _jumps refuses anything else
        spec, band = type(a.spec).__name__, ph.settled_bounds()
        return [Conflict((f"{loc}: {spec} (reacTime 0)", "TContR (continuous signals)"),
                         f"command {i - 1 if i else 'init'} asks {sig} to jump from {ph.before} "
                         f"to {ph.target} ± {ph.eps} with reacTime 0: a continuous speed cannot "
                         f"jump",
                         f"(declare-fun v () Real)"
                         f"(assert (<= {n(ph.before.lo)} v))(assert (<= v {n(ph.before.hi)}))"
                         f"(assert (<= {n(band.lo)} v))(assert (<= v {n(band.hi)}))")]
    return []


def check_output_timing(cps: CPS, loc: Loc, outputs: Sequence[Message]) -> list[Conflict]:
    """``SwSemantics`` puts send ``k`` within ``timingAcc`` of ``recv + procTime + d_0 + … + d_k``;
    ``eventSpacing`` puts it at least ``minGap`` after the previous event at ``loc``. When even
    the latest admissible time is too early, no execution exists: the conflict names both."""
    a = cps.agents[loc]
    if not isinstance(a, SoftwareAgent) or not outputs:
        return []
    gap = cps.network.min_gap
    out: list[Conflict] = []
    from roscert.verify import smt_real as n

    acc = Q(a.timing_acc)
    first = Q(a.proc_time) + outputs[0].delay + acc
    # r: the receive, s_k: send k; SwSemantics: |s_k − (r + procTime + d_0 + … + d_k)| <=
    # timingAcc; eventSpacing: consecutive events at loc at least minGap apart
    due = Q(a.proc_time)
    if first < gap:
        out.append(Conflict((f"{loc}: SwSemantics procTime {a.proc_time} + timingAcc {acc} "
                             f"(+ delay {outputs[0].delay})", f"network: minGap {gap}"),
                            "the first send would be less than minGap after its receive",
                            f"(declare-fun r () Real)(declare-fun s () Real)"
                            f"(assert (<= s (+ r {n(first)})))"
                            f"(assert (>= s (+ r {n(gap)})))"))
    for k in range(len(outputs)):
        due += outputs[k].delay
        if k and outputs[k].delay + 2 * acc < gap:
            before, at = due - outputs[k].delay, due
            out.append(Conflict((f"{loc}: output {k} delay {outputs[k].delay} ± timingAcc {acc}",
                                 f"network: minGap {gap}"),
                                f"sends {k - 1} and {k} would be less than minGap apart",
                                f"(declare-fun r () Real)(declare-fun a () Real)"
                                f"(declare-fun b () Real)"
                                f"(assert (>= a (+ r {n(before - acc)})))"
                                f"(assert (<= b (+ r {n(at + acc)})))"
                                f"(assert (>= b (+ a {n(gap)})))"))
    return out

