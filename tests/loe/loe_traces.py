"""A small valid three-location trace (train-like): sensor → controller → motor."""

from __future__ import annotations

import dataclasses
from fractions import Fraction as F

from hypothesis import strategies as st

from roscert.agents import PureHandler, SoftwareAgent
from roscert.loe import (
    Event,
    EventKind,
    EventRef,
    Topic,
    TopicInfo,
    mk_delayed_mesg,
    mk_imm_mesg,
)

PSENSOR = Topic("psensor", bool)
MOTOR = Topic("motor", F)
R, S = EventKind.RECEIVE, EventKind.SEND


def controller_program(side: bool) -> list[tuple[F, F]]:
    # Two outputs per alert: reverse now, then a slower speed 1/2 s later.
    v = F(-1) if side else F(1)
    return [(F(0), v), (F(1, 2), v / 2)]


CONTROLLER = SoftwareAgent(PureHandler(PSENSOR, MOTOR, controller_program), None,
                           (PSENSOR,), (MOTOR,), proc_time=F(1, 4), timing_acc=F(1, 10))

TOPIC_INFO = {
    "sensor": TopicInfo((), (PSENSOR,)),
    "ctrl": TopicInfo((PSENSOR,), (MOTOR,)),
    "motor": TopicInfo((MOTOR,), ()),
}


def acc_del_delay(_s: object, _r: object, d: F) -> bool:
    return F(0) < d < 1


def build_events(alerts: int = 2) -> list[Event]:
    """``alerts`` rounds, 10 s apart: sensor send, controller receive + 2 sends, 2 motor receives."""
    evs: list[Event] = []
    for k in range(alerts):
        t0 = F(1) + 10 * k
        side = k % 2 == 0
        alert = mk_imm_mesg(PSENSOR, side)
        s = Event("sensor", k, t0, S, alert, start_index=0)
        r = Event("ctrl", 3 * k, t0 + F(1, 2), R, alert, cause=s.ref)
        outs = [mk_delayed_mesg(MOTOR, p, d) for d, p in controller_program(side)]
        c0 = Event("ctrl", 3 * k + 1, r.time + F(1, 4) + F(1, 20), S, outs[0], start_index=0,
                   cause=r.ref)
        c1 = Event("ctrl", 3 * k + 2, r.time + F(1, 4) + F(1, 2), S, outs[1], start_index=1,
                   cause=r.ref)
        m0 = Event("motor", 2 * k, c0.time + F(1, 3), R, mk_imm_mesg(MOTOR, outs[0].payload),
                   cause=c0.ref)
        m1 = Event("motor", 2 * k + 1, c1.time + F(1, 3), R, mk_imm_mesg(MOTOR, outs[1].payload),
                   cause=c1.ref)
        evs += [s, r, c0, c1, m0, m1]
    return evs


def ref(loc: str, i: int) -> EventRef:
    return EventRef(loc, i)


Mutation = tuple[int, str, F, tuple[str, int]]


def mutations(*kinds: str) -> st.SearchStrategy[list[Mutation]]:
    """One to three edits of :func:`build_events`'s 12 events, each ``(which event, kind, a
    rational, a reference)``; ``kinds`` among ``time`` (a new time), ``cause`` (a new link),
    ``start`` (a send's start index), ``index`` (a new local index), ``payload`` (a motor
    command's payload) and ``drop`` (delete the event)."""
    return st.lists(st.tuples(
        st.integers(0, 11),
        st.sampled_from(kinds),
        st.fractions(min_value=0, max_value=25, max_denominator=20),
        st.tuples(st.sampled_from(["sensor", "ctrl", "motor"]), st.integers(0, 6)),
    ), min_size=1, max_size=3)


def mutated_events(edits: list[Mutation]) -> list[Event]:
    """:func:`build_events` with ``edits`` (from :func:`mutations`) applied in order."""
    evs = build_events()
    for which, what, q, (loc, idx) in edits:
        e = evs[which % len(evs)]
        if what == "time":
            new = dataclasses.replace(e, time=q)
        elif what == "cause":
            new = dataclasses.replace(e, cause=EventRef(loc, idx))
        elif what == "start":
            new = dataclasses.replace(e, start_index=idx) if e.is_send else e
        elif what == "index":
            new = dataclasses.replace(e, index=idx)
        elif what == "payload":
            new = dataclasses.replace(e, message=mk_imm_mesg(e.message.topic, q)
                                      if e.message.topic is MOTOR else e.message)
        else:
            evs = [x for x in evs if x is not e] or evs
            continue
        evs = [new if x is e else x for x in evs]
    return evs
