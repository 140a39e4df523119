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

from collections import deque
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
    handler's output (state threaded through earlier receives). Every send needs a paired
    receive; every receive with non-empty output needs a paired send; a receive pairs with one
    send (receives may overlap: two alerts less than ``procTime`` apart are answered by two
    sends, in either window order that fits). A send event carries one
    message, so a handler answering with more than one message cannot satisfy this semantics.
    ``until`` (seconds): receives later than ``until − procTime`` are not yet due.

    Violations are reported as ``"possibleDeqSendOncePair"``.
    """
    _local(local_events, loc)
    P = agent.proc_time
    name = "possibleDeqSendOncePair"
    out: list[Violation] = []
    state = agent.initial_state
    # Receives whose answer may still come (within procTime), with their single output message.
    open_: deque[tuple[Event, Message, bool]] = deque()

    def expire(now: Fraction | None) -> None:
        while open_ and (now is None or open_[0][0].time + P <= now):
            r, m, answered = open_.popleft()
            if not answered and (until is None or r.time + P <= until):
                out.append(Violation(name, (r.ref,),
                                     f"no send of {m!r} in ({r.time}, {r.time + P}) s"))

    for e in local_events:
        expire(e.time)
        if e.kind is EventKind.RECEIVE:
            state, outs = agent.step(state, e.message)
            if len(outs) > 1:
                out.append(Violation(name, (e.ref,),
                                     f"handler produced {len(outs)} messages; a legacy send "
                                     "carries one"))
            elif outs:
                open_.append((e, outs[0], False))
            continue
        # Each receive is answered by one send: pair with the earliest still-unanswered receive
        # whose window holds the send. All windows have the same length procTime, so within one
        # message this earliest-deadline-first choice finds a pairing whenever one exists.
        match = None
        for pos, (r, m, answered) in enumerate(open_):
            if not answered and r.index < e.index and r.time < e.time < r.time + P \
                    and m == e.message:
                match = pos
                break
        if match is None:
            out.append(Violation(name, (e.ref,),
                                 f"send of {e.message!r} at {e.time} s pairs with no receive "
                                 f"within procTime {P} s before it"))
        else:
            r, m, _ = open_[match]
            open_[match] = (r, m, True)
    expire(None)
    return out
