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
* a device's receives from one sender are in that sender's **send order**
  (``orderRespectingDelivery``, FIFO per sender/receiver pair), not in the order their intervals
  start: an external agent sends in list order (``externalCmdSemantics``), a software agent in
  handler order (``SwSemantics``: the outputs of one invocation in index order, the invocations in
  receive order). Every such receive is after the previous one, so the intervals are made
  monotone in that order (``lo_k ≥ lo_{k−1}``, ``hi_{k−1} ≤ hi_k``, as ``receive_intervals``
  does); an interval that becomes empty means no execution respects FIFO and is refused
  (soundness audit F8: ordering by interval start put a stop before a creep sent after it);
* a device receiving commands from several senders gets strictly ordered intervals across
  senders (FIFO only orders one link; overlapping windows allow every interleaving), checked by
  :func:`cps_schedules`; a software agent's receives are strictly ordered and must agree with
  each sender's send order.

Times: a send of an external agent lies in its window; delivery adds ``[lo, hi]`` of its link;
output ``k`` of a handler invoked at a receive in ``[r_lo, r_hi]`` is received in
``[r_lo, r_hi] + receive_intervals(d_0..d_k, …)[k]`` (the kernel's rule, one link per output).

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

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
    #: position of this send in the sender's local send order (0, 1, …): list order for an
    #: external agent, handler order for a software agent — the order FIFO delivers in.
    send_index: int = 0


@dataclass(frozen=True)
class MessageFlow:
    """Every receive of every execution, with its time interval, per location (``receives``),
    and for software agents the handler's outputs for each receive (``outputs``, same order).
    A software agent's receives are in its (determined) receive order. A device's receives from
    one sender are in that sender's send order (FIFO) with monotone intervals; receives from
    different senders are merged by interval start, which is the receive order only where their
    intervals are disjoint (:func:`cps_schedules` checks this for the actuator's commands)."""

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
    sent: dict[Loc, int] = {}  # sends so far per sender: the next send's local index

    def push(sender: Loc, r: Loc, msg: Message, d: QInterval) -> None:
        nonlocal seq
        seq += 1
        index = sent.get(sender, 0)
        sent[sender] = index + 1
        heapq.heappush(heap, (d.lo, seq, Delivery(sender, r, msg, d, index)))

    def deliver(sender: Loc, msg: Message, send: QInterval) -> None:
        r = _subscriber(cps, sender, msg)
        b = cps.network.bounds(sender, r)
        push(sender, r, msg, _plus(send, QInterval(b.lo, b.hi)))

    for loc, a in cps.agents.items():
        if isinstance(a, ExternalAgent):
            for s in a.sends:  # list order is the external agent's send order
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
        same = [p for p in prev if p.sender == dv.sender]
        if same and same[-1].send_index > dv.send_index:
            # the intervals order these receives against the send order: FIFO and the timing
            # specs contradict each other, and a handler run in interval order would be wrong
            raise VerificationError(
                f"agent {dv.receiver!r} would receive {dv.message.topic.name} (send "
                f"{dv.send_index} of {dv.sender!r}) after {same[-1].message.topic.name} (send "
                f"{same[-1].send_index}): against FIFO", field=f"{dv.receiver}",
                allowed="receive intervals in each sender's send order")
        states[dv.receiver], outs = agent.step(states[dv.receiver], dv.message)
        outputs.setdefault(dv.receiver, []).append(tuple(outs))
        for k, m in enumerate(outs):  # handler order is the agent's send order
            r = _subscriber(cps, dv.receiver, m)
            b = cps.network.bounds(dv.receiver, r)
            rel = receive_intervals([o.delay for o in outs[:k + 1]], agent.proc_time,
                                    agent.timing_acc, b.lo, b.hi)[-1]
            push(dv.receiver, r, m, _plus(dv.time, rel))
    ordered = {loc: (tuple(v) if isinstance(cps.agents[loc], SoftwareAgent)
                     else _fifo_order(loc, v)) for loc, v in receives.items()}
    return MessageFlow(ordered, {k: tuple(v) for k, v in outputs.items()})


def _fifo_order(loc: Loc, dvs: Sequence[Delivery]) -> tuple[Delivery, ...]:
    """A device's receives: per sender in send order (``orderRespectingDelivery``) with the
    intervals made monotone (each receive is after the previous one from that sender), then the
    senders merged by interval start (stable, so each sender's order is kept)."""
    chains: list[Delivery] = []
    for sender in dict.fromkeys(d.sender for d in dvs):
        chain = sorted((d for d in dvs if d.sender == sender), key=lambda d: d.send_index)
        los: list[Fraction] = []
        for d in chain:
            los.append(max(d.time.lo, los[-1]) if los else d.time.lo)
        his = [d.time.hi for d in chain]
        for k in range(len(his) - 2, -1, -1):
            his[k] = min(his[k], his[k + 1])
        for k, d in enumerate(chain):
            if los[k] > his[k]:
                raise VerificationError(
                    f"device {loc!r} cannot receive {d.message.topic.name} (send {d.send_index} "
                    f"of {sender!r}, time {d.time}) in FIFO order: after the earlier sends it "
                    f"is in [{los[k]}, {his[k]}], which is empty", field=f"{loc}",
                    allowed="receive intervals consistent with each sender's send order")
            chains.append(Delivery(d.sender, d.receiver, d.message, QInterval(los[k], his[k]),
                                   d.send_index))
    return tuple(sorted(chains, key=lambda d: d.time.lo))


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
        # Across senders FIFO says nothing: the order is determined only if every command is
        # surely after every earlier command of every other sender (dvs is sorted by start).
        latest: dict[Loc, Delivery] = {}
        for d in dvs:
            for other, e in latest.items():
                if other != d.sender and not e.time.hi < d.time.lo:
                    raise VerificationError(
                        f"device {loc!r} may receive {e.message.topic.name} from {other!r} "
                        f"(time {e.time}) and {d.message.topic.name} from {d.sender!r} "
                        f"(time {d.time}) in either order", field=f"{loc}",
                        allowed="one sender, or strictly ordered receives across senders")
            if d.sender not in latest or latest[d.sender].time.hi < d.time.hi:
                latest[d.sender] = d
        cmds: list[VelocityCommand] = []
        for d in dvs:
            ph = spec.phases_for(Q(0), None, d.message.payload, [Q(0)] * len(spec.signals))
            lin = ph[spec.signals[0]]
            if len(spec.signals) == 2:
                ang = ph[spec.signals[1]]
                cmds.append(VelocityCommand(d.time, lin.target, ang.target, lin.eps, ang.eps))
            else:
                cmds.append(VelocityCommand(d.time, lin.target, Q(0), lin.eps, Q(0)))
        out[loc] = UnicycleSchedule(tuple(cmds), spec.reac_time)
    return out
