"""Software-agent semantics (ROSCoq ``SwSemantics`` = ``RSwNodeSemanticsAux``, spec §1.6) and the
legacy single-send variant ``possibleDeqSendOncePair`` used by the train (``src/CPSUtils.v``).

``SwSemantics swn`` relates a software agent to its local trace: with ``P = procTime`` and
``A = timingAcc``, the trace is a sequence of blocks ``receive r, send_0, …, send_{k−1}`` where
``out = procOutMsgs swn evs r`` (the handler's output, state threaded through earlier receives),
``send_i`` is at index ``r.index + 1 + i``, has ``startIndex = i``, carries exactly ``out[i]``
(header included), and ``|t_r + minDelayForIndex(out, i) + P − t_{send_i}| ≤ A``
(``possibleDeqSendOncePair2``; errors do not accumulate). No send lacks such a receive, and the
first local event is never a send (``SwFirstMessageIsNotASend``).
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from typing import Any

from roscert.agents._handler import SoftwareAgent
from roscert.errors import InputError
from roscert.loe import Event, EventKind, EventRef, Loc, Message, Violation


def _local(local_events: Sequence[Event], loc: Loc) -> None:
    for e in local_events:
        if e.loc != loc:
            raise InputError(f"event {e.loc!r}#{e.index} is not at location {loc!r}",
                             field="local_events", allowed=f"events at {loc!r} only")


def check_sw_semantics(agent: SoftwareAgent[Any], local_events: Sequence[Event], loc: Loc, *,
                       until: Fraction | None = None) -> list[Violation]:
    """Check ROSCoq ``SwSemantics`` (spec §1.6) for ``agent`` on its local trace
    ``local_events`` (index order, at ``loc``) in one pass, threading the handler state.

    Every violation is reported under the name ``"SwSemantics"`` with the clause broken:
    (a) a send without a matching receive (wrong position, start index, message, cause link or
    time), (b) an output of a receive that is never sent. ``until`` (seconds): the trace ends
    there, so outputs whose latest admissible send time ``t_r + P + Σd + A`` is later are not
    yet due; ``None`` means the trace is complete.
    """
    _local(local_events, loc)
    P, A = agent.proc_time, agent.timing_acc
    out: list[Violation] = []
    state = agent.initial_state
    recv: Event | None = None          # the current block's receive
    outs: list[Message] = []           # its outputs (procOutMsgs)
    due: list[Fraction] = []           # minDelayForIndex(outs, i) + P, per output
    sent = 0                           # outputs of the block already matched

    def close_block() -> None:
        if recv is None:
            return
        for i in range(sent, len(outs)):
            if until is not None and recv.time + due[i] + A > until:
                break
            out.append(Violation("SwSemantics", (recv.ref,),
                                 f"(b) output {i} ({outs[i].topic.name}:{outs[i].payload!r}) of "
                                 f"the receive at {recv.time} s is never sent at index "
                                 f"{recv.index + 1 + i}"))

    for e in local_events:
        if e.kind is EventKind.RECEIVE:
            close_block()
            recv = e
            state, outs = agent.step(state, e.message)
            acc = Fraction(0)
            due = []
            for m in outs:
                acc += m.header.delay
                due.append(acc + P)
            sent = 0
            continue
        if recv is None:
            out.append(Violation("SwSemantics", (e.ref,),
                                 "(a) send before any receive (SwFirstMessageIsNotASend)"))
            continue
        si = e.index - recv.index - 1
        reason = None
        if si != sent or si >= len(outs):
            reason = (f"(a) send at index {e.index} is not output {sent} of the receive at index "
                      f"{recv.index}, which has {len(outs)} outputs")
        elif e.start_index != si:
            reason = f"(a) start index {e.start_index}, expected {si}"
        elif e.message != outs[si]:
            reason = f"(a) sent {e.message!r}, the handler's output {si} is {outs[si]!r}"
        elif e.cause is not None and e.cause != EventRef(recv.loc, recv.index):
            reason = (f"(a) cause link {e.cause.loc!r}#{e.cause.index} is not the receive at "
                      f"index {recv.index}")
        else:
            expected = recv.time + due[si]
            if abs(expected - e.time) > A:
                reason = (f"(a) sent at {e.time} s, expected {expected} s ± timingAcc {A} s "
                          f"(t_recv + procTime + minDelayForIndex)")
        if reason is not None:
            out.append(Violation("SwSemantics", (recv.ref, e.ref), reason))
            if si == sent and si < len(outs):
                sent += 1   # the slot is used up; don't also report it as never sent
            continue
        sent += 1
    close_block()
    return out


def check_sw_semantics_legacy(agent: SoftwareAgent[Any], local_events: Sequence[Event], loc: Loc,
                              *, until: Fraction | None = None) -> list[Violation]:
    """Check the 2015 software-node semantics of the train example, built on
    ``possibleDeqSendOncePair`` (``src/CPSUtils.v``): a receive at ``nd`` and a send at ``ns > nd``
    pair when ``t_recv < t_send < t_recv + procTime`` and the send's message list equals the
    handler's output (state threaded through earlier receives).

    **One message at a time** (the block structure of HEAD's ``SwSemantics``, spec §1.6: "no
    receive can be interleaved while outputs are pending"; ``docs/train.md``): the answer to a
    receive is the next event at the location, so a receive while an earlier receive's answer is
    pending is a violation — a burst of input waits, and the wait is delivery time. Every send
    needs the receive just before it; every receive with non-empty output needs its send. A send
    event carries one message, so a handler answering with more than one message cannot satisfy
    this semantics. ``until`` (seconds): receives later than ``until − procTime`` are not yet due.

    Violations are reported as ``"possibleDeqSendOncePair"``.
    """
    _local(local_events, loc)
    P = agent.proc_time
    name = "possibleDeqSendOncePair"
    out: list[Violation] = []
    state = agent.initial_state
    pending: tuple[Event, Message] | None = None   # the receive whose answer is due next

    for e in local_events:
        if e.kind is EventKind.RECEIVE:
            if pending is not None:
                r, m = pending
                out.append(Violation(name, (r.ref, e.ref),
                                     f"receive at {e.time} s while the answer {m!r} to the "
                                     f"receive at {r.time} s is pending (one message at a time)"))
            state, outs = agent.step(state, e.message)
            pending = None
            if len(outs) > 1:
                out.append(Violation(name, (e.ref,),
                                     f"handler produced {len(outs)} messages; a legacy send "
                                     "carries one"))
            elif outs:
                pending = (e, outs[0])
            continue
        if pending is None:
            out.append(Violation(name, (e.ref,),
                                 f"send of {e.message!r} at {e.time} s answers no receive (the "
                                 f"event before it is not a receive awaiting an answer)"))
            continue
        r, m = pending
        pending = None
        if not (r.time < e.time < r.time + P) or m != e.message:
            out.append(Violation(name, (r.ref, e.ref),
                                 f"send of {e.message!r} at {e.time} s does not answer the "
                                 f"receive at {r.time} s: expected {m!r} in ({r.time}, "
                                 f"{r.time + P}) s"))
    if pending is not None:
        r, m = pending
        if until is None or r.time + P <= until:
            out.append(Violation(name, (r.ref,), f"no send of {m!r} in ({r.time}, {r.time + P}) s"))
    return out
