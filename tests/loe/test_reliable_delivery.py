from __future__ import annotations

import dataclasses
from fractions import Fraction as F

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from loe_traces import (
    MOTOR,
    PSENSOR,
    TOPIC_INFO,
    Mutation,
    acc_del_delay,
    build_events,
    mutated_events,
    mutations,
)

from roscert.errors import InputError
from roscert.loe import (
    DelayBounds,
    Event,
    EventKind,
    EventRef,
    ReliableDeliveryChecker,
    TopicInfo,
    Trace,
    check_reliable_delivery,
    check_reliable_delivery_stream,
    iter_trace_by_time,
    mk_imm_mesg,
    possible_send_recv_pair,
)


def axioms(evs: list[Event], **kw: object) -> tuple[set[str], set[str]]:
    tr = Trace(evs)
    whole = {v.axiom for v in check_reliable_delivery(tr, TOPIC_INFO, acc_del_delay, **kw)}  # type: ignore[arg-type]
    streamed = {v.axiom for v in check_reliable_delivery_stream(
        iter_trace_by_time(tr), TOPIC_INFO, acc_del_delay, horizon=F(1), **kw)}  # type: ignore[arg-type]
    return whole, streamed


def at(evs: list[Event], loc: str, i: int) -> Event:
    return next(e for e in evs if (e.loc, e.index) == (loc, i))


def swap(evs: list[Event], loc: str, i: int, **kw: object) -> list[Event]:
    return [dataclasses.replace(e, **kw) if (e.loc, e.index) == (loc, i) else e for e in evs]


def test_valid_run_is_reliable() -> None:
    assert axioms(build_events(3)) == (set(), set())


def test_possible_send_recv_pair_parts() -> None:
    evs = build_events(1)
    s, r = at(evs, "ctrl", 2), at(evs, "motor", 1)
    assert possible_send_recv_pair(s, r, TOPIC_INFO, acc_del_delay)
    # Headers may differ (the send had a delay, the receive's copy has none) ...
    assert s.message.header != r.message.header
    # ... but payloads may not; nor may the delay be unacceptable.
    other = dataclasses.replace(r, message=mk_imm_mesg(MOTOR, F(7)))
    assert not possible_send_recv_pair(s, other, TOPIC_INFO, acc_del_delay)
    late = dataclasses.replace(r, time=s.time + 1)
    assert not possible_send_recv_pair(s, late, TOPIC_INFO, acc_del_delay)
    info = {**TOPIC_INFO, "ctrl": TopicInfo((PSENSOR,), ())}
    assert not possible_send_recv_pair(s, r, info, acc_del_delay)


@pytest.mark.parametrize(
    ("mutate", "axiom"),
    [
        (lambda evs: swap(evs, "motor", 0, cause=None), "recvSend"),
        (lambda evs: swap(evs, "motor", 0, message=mk_imm_mesg(MOTOR, F(5))), "recvSend"),
        (lambda evs: swap(evs, "motor", 0, cause=EventRef("ctrl", 0)), "recvSend"),
        # One send delivered twice to the motor.
        (lambda evs: swap(evs, "motor", 1, cause=EventRef("ctrl", 1)), "noDuplicateDelivery"),
        (lambda evs: swap(evs, "ctrl", 0, message=mk_imm_mesg(MOTOR, F(1))), "noSpamRecv"),
    ],
)
def test_mutations(mutate, axiom: str) -> None:  # type: ignore[no-untyped-def]
    whole, streamed = axioms(mutate(build_events(2)))
    assert axiom in whole
    assert axiom in streamed


def test_undelivered_send_and_grace() -> None:
    evs = [e for e in build_events(2) if (e.loc, e.index) != ("motor", 3)]
    whole, streamed = axioms(evs)
    assert "eventualDelivery" in whole and "eventualDelivery" in streamed
    # The lost send is the last one; a grace period covering it excuses it.
    assert axioms(evs, grace=F(1)) == (set(), set())
    # The first round's send is not covered by the grace period.
    evs = [e for e in build_events(2) if (e.loc, e.index) != ("motor", 0)]
    evs = [dataclasses.replace(e, index=e.index - 1) if e.loc == "motor" else e for e in evs]
    whole, _ = axioms(evs, grace=F(1))
    assert "eventualDelivery" in whole


def test_fifo_violation() -> None:
    evs = build_events(1)
    m0, m1 = at(evs, "motor", 0), at(evs, "motor", 1)
    # The motor receives ctrl#2's message first, then ctrl#1's.
    swapped = [e for e in evs if e.loc != "motor"] + [
        dataclasses.replace(m1, index=0, time=m0.time, cause=m1.cause),
        dataclasses.replace(m0, index=1, time=m1.time, cause=m0.cause),
    ]
    whole, streamed = axioms(swapped)
    assert "orderRespectingDelivery" in whole and "orderRespectingDelivery" in streamed


def test_unknown_location_is_input_error() -> None:
    with pytest.raises(InputError) as ei:
        check_reliable_delivery(Trace(build_events(1)), {"ctrl": TOPIC_INFO["ctrl"]},
                                acc_del_delay)
    assert ei.value.field == "topic_info"


@settings(max_examples=150, deadline=None)
@given(mutations("time", "cause", "drop", "payload"))
def test_stream_and_trace_checkers_agree(edits: list[Mutation]) -> None:
    tr = Trace(mutated_events(edits))
    whole = check_reliable_delivery(tr, TOPIC_INFO, acc_del_delay)
    streamed = check_reliable_delivery_stream(iter_trace_by_time(tr), TOPIC_INFO, acc_del_delay)
    assert sorted(map(str, whole)) == sorted(map(str, streamed))


@settings(max_examples=300, deadline=None)
@given(st.fractions(min_value=0, max_value=3, max_denominator=12),
       st.fractions(min_value=0, max_value=3, max_denominator=12),
       st.fractions(min_value=0, max_value=2, max_denominator=6),
       st.one_of(st.none(), st.fractions(min_value=0, max_value=2, max_denominator=6)),
       st.booleans(), st.booleans())
def test_delay_bounds_fast_path_matches_call(ts: F, tr: F, lo: F, hi: F | None, lo_open: bool,
                                             hi_open: bool) -> None:
    if hi is not None and hi < lo:
        lo, hi = hi, lo
    bounds = DelayBounds(lo, hi, lo_open, hi_open)
    s = Event("ctrl", 0, ts, EventKind.SEND, mk_imm_mesg(MOTOR, F(1)), start_index=0)
    r = Event("motor", 0, tr, EventKind.RECEIVE, mk_imm_mesg(MOTOR, F(1)), cause=s.ref)
    chk = ReliableDeliveryChecker(TOPIC_INFO, bounds)
    chk.feed(s)
    chk.feed(r)
    ok = not chk.finish()
    assert ok == bounds("ctrl", "motor", tr - ts)
    d = tr - ts
    expected = (lo < d or (not lo_open and d == lo)) and (
        hi is None or d < hi or (not hi_open and d == hi))
    assert bounds("ctrl", "motor", d) == expected


def test_delay_bounds_validation() -> None:
    with pytest.raises(InputError) as ei:
        DelayBounds(F(1), F(0))
    assert ei.value.field == "hi"
    with pytest.raises(InputError):
        DelayBounds(0.5, None)  # type: ignore[arg-type]


def test_repeated_index_links_to_the_first_event_in_both_checkers() -> None:
    # A repeated local index (flagged by the event axioms' indexDistinct) must not make the two
    # delivery checkers disagree: both resolve ctrl#0's cause sensor#0 to the first such event.
    evs = build_events(1)
    first = at(evs, "sensor", 0)
    twin = dataclasses.replace(first, time=first.time + F(1, 10),
                               message=mk_imm_mesg(PSENSOR, not first.message.payload))
    evs = [first, twin] + [e for e in evs if e is not first]
    whole = check_reliable_delivery(Trace(evs), TOPIC_INFO, acc_del_delay)
    streamed = check_reliable_delivery_stream(iter_trace_by_time(Trace(evs)), TOPIC_INFO,
                                              acc_del_delay)
    assert sorted(map(str, whole)) == sorted(map(str, streamed))
    assert not any(v.axiom == "recvSend" for v in streamed)  # paired with the first, valid send
