"""From a whole CPS to the kernel's inputs: run every handler exactly on the messages it will
receive and bound every receive time by an interval (``SwSemantics`` + ``accDelDelay``, spec
§1.6–§1.7), then read each actuator's commands as a :class:`~roscert.verify.UnicycleSchedule`.

Review note (trusted base, like ``robots/icreate/_certify.py``): a mistake here would prove a
claim about the wrong commands or times. The mapping is sound only under the conditions it
checks (each raises :class:`~roscert.errors.VerificationError` naming the location or topic):

* the network is ``EOReliableDelivery`` (a message is never lost) and every topic that carries a
  message has exactly **one** subscriber — ``eventualDelivery`` promises delivery to *some*
  subscriber, which is then that one; ``recvSend`` says nothing else is ever received;
* software agents use ``SwSemantics`` (not the legacy single-send semantics); a stateful handler
  is run in receive order, so an agent's receive intervals must be strictly ordered (the order
  is then the same in every execution);
* devices only receive (no sensors: their sends depend on the physics) and each receiving
  device's spec is a :class:`~roscert.physics.VelocityActuator` with one actuated signal (a
  robot on a line: ``x' = v``, modelled as a unicycle whose heading stays exactly 0) or two
  (a unicycle: ``linear``, ``angular``, the ``HwAgent`` convention), starting at rest under a
  zero command with zero accuracy (``initialVel``, ``motorPrec0``);
* a device receiving from several senders gets strictly ordered intervals (FIFO only orders one
  link).

Times: a send of an external agent lies in its window; delivery adds ``[lo, hi]`` of its link;
output ``k`` of a handler invoked at a receive in ``[r_lo, r_hi]`` is received in
``[r_lo, r_hi] + receive_intervals(d_0..d_k, …)[k]`` (the kernel's rule, one link per output).
"""

from __future__ import annotations

import heapq
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert.agents import QInterval, SoftwareAgent
from roscert.cps import CPS, DeviceAgent, ExternalAgent
from roscert.errors import VerificationError
from roscert.loe import Loc, Message
from roscert.physics import VelocityActuator
from roscert.verify._kernel._reach import UnicycleSchedule, VelocityCommand
from roscert.verify._kernel._timing import receive_intervals

__all__ = ["Delivery", "MessageFlow", "cps_message_flow", "cps_schedules"]

Q = Fraction


@dataclass(frozen=True)
class Delivery:
    """One message ``message`` from ``sender`` received at ``receiver`` at a time in ``time``
    (seconds since the start of the run)."""

    sender: Loc
    receiver: Loc
    message: Message
    time: QInterval


@dataclass(frozen=True)
class MessageFlow:
    """Every receive of every execution, with its time interval, per location in receive
    order (``receives``), and for software agents the handler's outputs for each receive
    (``outputs``, same order)."""

    receives: Mapping[Loc, tuple[Delivery, ...]]
    outputs: Mapping[Loc, tuple[tuple[Message, ...], ...]]


def _plus(a: QInterval, b: QInterval) -> QInterval:
    return QInterval(a.lo + b.lo, a.hi + b.hi)


def _subscriber(cps: CPS, sender: Loc, msg: Message) -> Loc:
    subs = [r for r in cps.subscribers(msg.topic) if r != sender]
    if len(subs) != 1:
        raise VerificationError(
            f"topic {msg.topic.name!r} (sent by {sender!r}) has {len(subs)} subscribers; "
            f"EOReliableDelivery only promises delivery to some subscriber",
            field=f"topic {msg.topic.name}", allowed="exactly one subscriber per topic")
    return subs[0]


def cps_message_flow(cps: CPS, *, max_receives: int = 10_000) -> MessageFlow:
    """Run the CPS's handlers exactly on the messages they will receive and bound every receive
    time (module notes). ``max_receives`` guards against a CPS whose messages never stop."""
    if not cps.network.reliable:
        raise VerificationError("the network is not EOReliableDelivery: a command may be lost",
                                field="network.reliable", allowed="True")
    for loc, a in cps.agents.items():
        if loc in cps.legacy:
            raise VerificationError(f"agent {loc!r} uses the legacy single-send semantics",
                                    field=f"{loc}.legacy", allowed="SwSemantics")
        if isinstance(a, DeviceAgent) and a.publishes:
            raise VerificationError(f"device {loc!r} publishes (a sensor): its sends depend on "
                                    f"the physics, which this mapping does not model",
                                    field=f"{loc}.publishes", allowed="actuators only")
    heap: list[tuple[Fraction, int, Delivery]] = []
    seq = 0

    def deliver(sender: Loc, msg: Message, send: QInterval) -> None:
        nonlocal seq
        r = _subscriber(cps, sender, msg)
        b = cps.network.bounds(sender, r)
        d = _plus(send, QInterval(b.lo, b.hi))
        seq += 1
        heapq.heappush(heap, (d.lo, seq, Delivery(sender, r, msg, d)))

    for loc, a in cps.agents.items():
        if isinstance(a, ExternalAgent):
            for s in a.sends:
                deliver(loc, s.message, s.window)
    states: dict[Loc, Any] = {loc: a.initial_state for loc, a in cps.agents.items()
                              if isinstance(a, SoftwareAgent)}
    receives: dict[Loc, list[Delivery]] = {}
    outputs: dict[Loc, list[tuple[Message, ...]]] = {}
    count = 0
    while heap:
        _, _, dv = heapq.heappop(heap)
        count += 1
        if count > max_receives:
            raise VerificationError(f"more than {max_receives} receives: the CPS does not come "
                                    f"to rest", field="max_receives", allowed="a finite run")
        receives.setdefault(dv.receiver, []).append(dv)
        agent = cps.agents[dv.receiver]
        if not isinstance(agent, SoftwareAgent):
            continue
        prev = receives[dv.receiver][:-1]
        if prev and not prev[-1].time.hi < dv.time.lo:
            raise VerificationError(
                f"agent {dv.receiver!r} may receive {prev[-1].message.topic.name} and "
                f"{dv.message.topic.name} in either order (times {prev[-1].time} and "
                f"{dv.time})", field=f"{dv.receiver}", allowed="strictly ordered receives")
        states[dv.receiver], outs = agent.step(states[dv.receiver], dv.message)
        outputs.setdefault(dv.receiver, []).append(tuple(outs))
        for k, m in enumerate(outs):
            r = _subscriber(cps, dv.receiver, m)
            b = cps.network.bounds(dv.receiver, r)
            rel = receive_intervals([o.delay for o in outs[:k + 1]], agent.proc_time,
                                    agent.timing_acc, b.lo, b.hi)[-1]
            seq += 1
            d = _plus(dv.time, rel)
            heapq.heappush(heap, (d.lo, seq, Delivery(dv.receiver, r, m, d)))
    return MessageFlow({k: tuple(v) for k, v in receives.items()},
                       {k: tuple(v) for k, v in outputs.items()})


def _actuator(cps: CPS, loc: Loc) -> VelocityActuator:
    a = cps.agents.get(loc)
    if not isinstance(a, DeviceAgent):
        raise VerificationError(f"{loc!r} is not a device agent", field="robot.loc",
                                allowed=", ".join(str(k) for k, v in cps.agents.items()
                                                  if isinstance(v, DeviceAgent)) or "none")
    spec = a.spec
    if not isinstance(spec, VelocityActuator) or len(spec.signals) not in (1, 2):
        raise VerificationError(f"device {loc!r} is not a VelocityActuator with 1 or 2 signals",
                                field=f"{loc}.spec", allowed="VelocityActuator (line or unicycle)")
    return spec


def cps_schedules(cps: CPS, robots: Sequence[Loc], *, flow: MessageFlow | None = None
                  ) -> dict[Loc, UnicycleSchedule]:
    """One :class:`UnicycleSchedule` per actuator location in ``robots`` (times since the start
    of the run): its commands in receive order with their receive intervals and ``motorPrec``.
    A one-signal actuator becomes a unicycle with ``angular = 0`` exactly (heading stays 0)."""
    flow = flow if flow is not None else cps_message_flow(cps)
    out: dict[Loc, UnicycleSchedule] = {}
    for loc in robots:
        spec = _actuator(cps, loc)
        assert spec.initial_values is not None
        init = spec.phases_for(Q(0), None, spec.initial_cmd, list(spec.initial_values))
        if any(v != 0 for v in spec.initial_values) or any(
                ph.target != 0 or ph.eps != 0 for ph in init.values()):
            raise VerificationError(f"device {loc!r} does not start at rest under an exact zero "
                                    f"command", field=f"{loc}.initial_cmd",
                                    allowed="initial values 0, initial command 0 with accuracy 0")
        dvs = [d for d in flow.receives.get(loc, ()) if d.message.topic == spec.topic]
        if not dvs:
            raise VerificationError(f"device {loc!r} never receives a command", field=f"{loc}",
                                    allowed="a CPS that sends it commands")
        senders = {d.sender for d in dvs}
        cmds: list[VelocityCommand] = []
        for k, d in enumerate(dvs):
            if k and len(senders) > 1 and not dvs[k - 1].time.hi < d.time.lo:
                raise VerificationError(f"device {loc!r} gets commands from {sorted(map(str, senders))} "
                                        f"in an order that is not determined",
                                        field=f"{loc}", allowed="one sender, or ordered receives")
            ph = spec.phases_for(Q(0), None, d.message.payload, [Q(0)] * len(spec.signals))
            lin = ph[spec.signals[0]]
            if len(spec.signals) == 2:
                ang = ph[spec.signals[1]]
                cmds.append(VelocityCommand(d.time, lin.target, ang.target, lin.eps, ang.eps))
            else:
                cmds.append(VelocityCommand(d.time, lin.target, Q(0), lin.eps, Q(0)))
        out[loc] = UnicycleSchedule(tuple(cmds), spec.reac_time)
    return out
