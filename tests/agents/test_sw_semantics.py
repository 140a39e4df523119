from __future__ import annotations

import dataclasses
from fractions import Fraction as F

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roscert.agents import (
    PureHandler,
    SoftwareAgent,
    check_sw_semantics,
    check_sw_semantics_legacy,
    proc_out_msgs,
)
from roscert.errors import InputError
from roscert.loe import (
    Event,
    EventKind,
    EventRef,
    Message,
    Topic,
    min_delay_for_index,
    mk_delayed_mesg,
    mk_imm_mesg,
)

SENSOR = Topic("psensor", bool)
MOTOR = Topic("motor", F)
R, S = EventKind.RECEIVE, EventKind.SEND
P, A = F(1, 4), F(1, 10)


def program(side: bool) -> list[tuple[F, F]]:
    v = F(-1) if side else F(1)
    return [(F(0), v), (F(1, 2), v / 2), (F(1, 3), F(0))]


AGENT = SoftwareAgent(PureHandler(SENSOR, MOTOR, program), None, (SENSOR,), (MOTOR,), P, A)


def block(start: int, t: F, side: bool, jitter: tuple[F, ...] = (F(0), F(0), F(0))
          ) -> list[Event]:
    """A receive and its three sends at t + P + Σd + jitter."""
    r = Event("ctrl", start, t, R, mk_imm_mesg(SENSOR, side))
    evs, acc = [r], F(0)
    for i, (d, p) in enumerate(program(side)):
        acc += d
        evs.append(Event("ctrl", start + 1 + i, t + P + acc + jitter[i], S,
                         mk_delayed_mesg(MOTOR, p, d), start_index=i, cause=r.ref))
    return evs


def good() -> list[Event]:
    return block(0, F(1), True, (F(1, 10), F(-1, 10), F(0))) + block(4, F(10), False)


def reasons(evs: list[Event], **kw: object) -> list[str]:
    return [v.reason for v in check_sw_semantics(AGENT, evs, "ctrl", **kw)]  # type: ignore[arg-type]


def test_good_blocks_pass() -> None:
    assert check_sw_semantics(AGENT, good(), "ctrl") == []


def test_errors_do_not_accumulate() -> None:
    # Each send is within timingAcc of the absolute schedule t_r + P + Σ_{j≤i} d_j.
    evs = block(0, F(1), True, (A, A, A))
    assert check_sw_semantics(AGENT, evs, "ctrl") == []
    evs = block(0, F(1), True, (F(0), F(0), A + F(1, 100)))
    (v,) = check_sw_semantics(AGENT, evs, "ctrl")
    assert v.axiom == "SwSemantics" and v.events == (EventRef("ctrl", 0), EventRef("ctrl", 3))


@pytest.mark.parametrize(
    ("mutate", "fragment"),
    [
        (lambda evs: evs[1:], "(a) send before any receive"),
        (lambda evs: [dataclasses.replace(e, message=mk_delayed_mesg(MOTOR, F(2), F(0)))
                      if e.index == 1 else e for e in evs], "the handler's output"),
        # Header is part of the message: same payload, wrong delay.
        (lambda evs: [dataclasses.replace(e, message=mk_imm_mesg(MOTOR, F(-1, 2)))
                      if e.index == 2 else e for e in evs], "the handler's output"),
        (lambda evs: [dataclasses.replace(e, start_index=0) if e.index == 2 else e for e in evs],
         "start index"),
        (lambda evs: [e for e in evs if e.index != 3] , "never sent"),
        (lambda evs: [dataclasses.replace(e, cause=EventRef("ctrl", 4)) if e.index == 1 else e
                      for e in evs], "cause link"),
    ],
)
def test_mutations(mutate, fragment: str) -> None:  # type: ignore[no-untyped-def]
    evs = mutate(good())
    # Re-index densely after deletions so only the intended clause breaks.
    got = reasons(evs)
    assert any(fragment in r for r in got), got


def test_missing_output_at_end_and_until() -> None:
    evs = good()[:-1]
    assert any("never sent" in r for r in reasons(evs))
    # The trace ends before the last output is due: not yet a violation.
    assert reasons(evs, until=F(10) + P + F(5, 6)) == []
    assert reasons(evs, until=F(10) + P + F(5, 6) + A) != []


def test_state_is_threaded() -> None:
    # A counter agent: answers the n-th input with n.
    class Counter:
        def handle(self, state: int, msg: Message) -> tuple[int, list[Message]]:
            return state + 1, [mk_imm_mesg(MOTOR, F(state + 1))]

    agent = SoftwareAgent(Counter(), 0, (SENSOR,), (MOTOR,), P, A)
    evs: list[Event] = []
    for k in range(3):
        r = Event("c", 2 * k, F(1 + k), R, mk_imm_mesg(SENSOR, True))
        evs += [r, Event("c", 2 * k + 1, r.time + P, S, mk_imm_mesg(MOTOR, F(k + 1)),
                         start_index=0, cause=r.ref)]
    assert check_sw_semantics(agent, evs, "c") == []
    assert proc_out_msgs(agent, evs, 4) == [mk_imm_mesg(MOTOR, F(3))]
    assert proc_out_msgs(agent, evs, 99) == []
    wrong = evs[:-1] + [dataclasses.replace(evs[-1], message=mk_imm_mesg(MOTOR, F(1)))]
    assert len(check_sw_semantics(agent, wrong, "c")) == 1


def test_foreign_events_rejected() -> None:
    with pytest.raises(InputError) as ei:
        check_sw_semantics(AGENT, good(), "elsewhere")
    assert ei.value.field == "local_events"


def test_legacy_single_send() -> None:
    ctrl = SoftwareAgent(PureHandler(SENSOR, MOTOR, lambda side: [(F(0), F(-1) if side else F(1))]),
                         None, (SENSOR,), (MOTOR,), proc_time=F(1), timing_acc=F(1, 3))
    r0 = Event("c", 0, F(2), R, mk_imm_mesg(SENSOR, True))
    s0 = Event("c", 1, F(5, 2), S, mk_imm_mesg(MOTOR, F(-1)), start_index=0)
    r1 = Event("c", 2, F(10), R, mk_imm_mesg(SENSOR, False))
    s1 = Event("c", 3, F(21, 2), S, mk_imm_mesg(MOTOR, F(1)), start_index=0)
    assert check_sw_semantics_legacy(ctrl, [r0, s0, r1, s1], "c") == []
    late = dataclasses.replace(s1, time=F(11))  # t_send < t_recv + procTime is strict
    vs = check_sw_semantics_legacy(ctrl, [r0, s0, r1, late], "c")
    # one violation: the send after the receive does not answer it (one message at a time)
    assert {v.axiom for v in vs} == {"possibleDeqSendOncePair"} and len(vs) == 1
    assert vs[0].events == (r1.ref, late.ref) and "does not answer" in vs[0].reason
    wrong = dataclasses.replace(s0, message=mk_imm_mesg(MOTOR, F(1)))
    assert len(check_sw_semantics_legacy(ctrl, [r0, wrong, r1, s1], "c")) == 1
    assert check_sw_semantics_legacy(ctrl, [r0, s0, r1], "c", until=F(21, 2)) == []
    assert len(check_sw_semantics_legacy(ctrl, [r0, s0, r1], "c")) == 1


def literal_sw_semantics(agent: SoftwareAgent[None], evs: list[Event]) -> bool:
    """``RSwNodeSemanticsAux`` transcribed literally from spec §1.6 (quantifiers as loops)."""
    by_index = {e.index: e for e in evs}

    def pair(out: list[Message], nd: int, ns: int, si: int) -> bool:
        r, s = by_index.get(nd), by_index.get(ns)
        if r is None or s is None or not r.is_receive or not s.is_send:
            return False
        k = s.start_index
        return (ns == nd + 1 + si and si == k and si < len(out) and s.message == out[si]
                and abs(r.time + min_delay_for_index(out, si) + agent.proc_time - s.time)
                <= agent.timing_acc)

    for n, e in by_index.items():
        if e.is_send and not any(pair(proc_out_msgs(agent, evs, m), m, n, si)
                                 for m in by_index for si in range(len(by_index))):
            return False
        if e.is_receive:
            out = proc_out_msgs(agent, evs, n)
            if not all(any(pair(out, n, m, i) for m in by_index) for i in range(len(out))):
                return False
    return True


_EDIT = st.tuples(st.integers(0, 7), st.sampled_from(["jitter", "drop", "start", "payload"]),
                  st.fractions(min_value=-F(1, 5), max_value=F(1, 5), max_denominator=40))


@settings(max_examples=200, deadline=None)
@given(st.lists(_EDIT, max_size=3))
def test_agrees_with_literal_definition(edits: list) -> None:  # type: ignore[type-arg]
    evs = good()
    for which, what, q in edits:
        e = evs[which % len(evs)]
        if what == "jitter":
            new = dataclasses.replace(e, time=e.time + q)
        elif what == "start" and e.is_send:
            new = dataclasses.replace(e, start_index=int(abs(q) * 10) % 3)
        elif what == "payload" and e.is_send:
            new = dataclasses.replace(e, message=mk_delayed_mesg(MOTOR, q, e.message.delay))
        elif what == "drop":
            pos = evs.index(e)
            evs = evs[:pos] + [dataclasses.replace(x, index=x.index - 1,
                                                   cause=None if x.is_send else x.cause)
                               for x in evs[pos + 1:]]
            evs = [dataclasses.replace(x, cause=None) for x in evs]
            continue
        else:
            continue
        evs = [new if x is e else x for x in evs]
    # Keep the trace a valid local sequence (times increase) so only SwSemantics is at stake.
    if any(a.time >= b.time for a, b in zip(evs, evs[1:], strict=False)):
        return
    evs = [dataclasses.replace(x, cause=None) for x in evs]
    assert (check_sw_semantics(AGENT, evs, "ctrl") == []) == literal_sw_semantics(AGENT, evs)
