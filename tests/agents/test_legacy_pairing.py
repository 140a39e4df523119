"""``possibleDeqSendOncePair`` (spec §1.6, last bullet) pairs each receive with its own send:
receives closer than ``procTime`` are both answered, and a send cannot answer a receive twice."""

from __future__ import annotations

from fractions import Fraction as F

from roscert.agents import PureHandler, SoftwareAgent, check_sw_semantics_legacy
from roscert.loe import Event, EventKind, Topic, mk_imm_mesg

PSENSOR = Topic("PSENSOR", bool)
MOTOR = Topic("MOTOR", F)
R, S = EventKind.RECEIVE, EventKind.SEND
# the train's controller: right alert -> -1, left alert -> +1, procTime 1/2 (legacy window)
CTRL = SoftwareAgent(PureHandler(PSENSOR, MOTOR, lambda side: [(F(0), F(-1) if side else F(1))]),
                     None, (PSENSOR,), (MOTOR,), proc_time=F(1, 2), timing_acc=F(1, 3))


def _trace(*rows: tuple[str, str, bool | int]) -> list[Event]:
    evs = []
    for i, (kind, t, payload) in enumerate(rows):
        if kind == "r":
            evs.append(Event("c", i, F(t), R, mk_imm_mesg(PSENSOR, bool(payload))))
        else:
            evs.append(Event("c", i, F(t), S, mk_imm_mesg(MOTOR, F(payload)), start_index=0))
    return evs


def test_receives_within_proc_time_are_both_answered() -> None:
    # two right alerts 1/5 s apart, each answered inside its own window (t_r, t_r + 1/2):
    # send 21/20 answers the receive at 1, send 13/10 the receive at 6/5
    evs = _trace(("r", "1", True), ("r", "6/5", True), ("s", "21/20", -1), ("s", "13/10", -1))
    evs = sorted(evs, key=lambda e: e.time)
    evs = [Event("c", i, e.time, e.kind, e.message, e.start_index) for i, e in enumerate(evs)]
    assert [(e.kind, e.time) for e in evs] == [(R, 1), (S, F(21, 20)), (R, F(6, 5)),
                                               (S, F(13, 10))]
    assert check_sw_semantics_legacy(CTRL, evs, "c") == []
    # both sends after both receives, each inside both windows: still a valid pairing
    both = _trace(("r", "1", True), ("r", "11/10", True), ("s", "6/5", -1), ("s", "13/10", -1))
    assert check_sw_semantics_legacy(CTRL, both, "c") == []


def test_one_send_cannot_answer_two_receives() -> None:
    evs = _trace(("r", "1", True), ("r", "11/10", True), ("s", "6/5", -1))
    vs = check_sw_semantics_legacy(CTRL, evs, "c")
    assert len(vs) == 1 and vs[0].axiom == "possibleDeqSendOncePair"
    assert vs[0].events[0].index == 1   # the second receive is the unanswered one
    # a second send after the second window closed does not rescue it
    late = _trace(("r", "1", True), ("r", "11/10", True), ("s", "6/5", -1), ("s", "8/5", -1))
    vs = check_sw_semantics_legacy(CTRL, late, "c")
    assert {v.axiom for v in vs} == {"possibleDeqSendOncePair"} and len(vs) == 2
    assert {v.events[0].index for v in vs} == {1, 3}   # unanswered receive, unpaired send
