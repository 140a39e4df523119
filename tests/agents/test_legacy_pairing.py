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


def test_receives_within_proc_time_are_both_answered_one_at_a_time() -> None:
    # two right alerts 1/5 s apart, each answered inside its own window (t_r, t_r + 1/2) before
    # the next receive: send 21/20 answers the receive at 1, send 13/10 the receive at 6/5
    evs = _trace(("r", "1", True), ("r", "6/5", True), ("s", "21/20", -1), ("s", "13/10", -1))
    evs = sorted(evs, key=lambda e: e.time)
    evs = [Event("c", i, e.time, e.kind, e.message, e.start_index) for i, e in enumerate(evs)]
    assert [(e.kind, e.time) for e in evs] == [(R, 1), (S, F(21, 20)), (R, F(6, 5)),
                                               (S, F(13, 10))]
    assert check_sw_semantics_legacy(CTRL, evs, "c") == []


def test_an_interleaved_run_is_refused() -> None:
    # recv, recv, send, send: each send is inside some window, but the second receive happens
    # while the answer to the first is pending — one message at a time (SwSemantics' blocks,
    # docs/train.md) refuses it
    both = _trace(("r", "1", True), ("r", "11/10", True), ("s", "6/5", -1), ("s", "13/10", -1))
    vs = check_sw_semantics_legacy(CTRL, both, "c")
    assert vs and {v.axiom for v in vs} == {"possibleDeqSendOncePair"}
    assert "one message at a time" in vs[0].reason and vs[0].events == (both[0].ref, both[1].ref)


def test_a_send_outside_its_window_is_refused() -> None:
    late = _trace(("r", "1", True), ("s", "8/5", -1))
    vs = check_sw_semantics_legacy(CTRL, late, "c")
    assert len(vs) == 1 and "does not answer" in vs[0].reason
    wrong = _trace(("r", "1", True), ("s", "6/5", 1))   # a right alert is answered with -1
    assert len(check_sw_semantics_legacy(CTRL, wrong, "c")) == 1
    unanswered = _trace(("r", "1", True))
    assert len(check_sw_semantics_legacy(CTRL, unanswered, "c")) == 1
    assert check_sw_semantics_legacy(CTRL, unanswered, "c", until=F(5, 4)) == []   # not yet due
