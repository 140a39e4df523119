from __future__ import annotations

from fractions import Fraction as F

import pytest
from loe_traces import CONTROLLER, MOTOR, PSENSOR, build_events

from roscert.errors import InputError
from roscert.loe import (
    Trace,
    filter_payloads_upto_index,
    filter_payloads_upto_time,
    holds_upto_next_event,
    last_payload_and_time,
    latest_evt,
    min_delay_for_index,
    mk_delayed_mesg,
    num_prev_evts,
    prev_processed_events,
    proc_out_msgs,
)


@pytest.fixture
def motor() -> list:
    return list(Trace(build_events(3)).at("motor"))


def test_num_prev_evts_spec(motor: list) -> None:
    for e in motor:
        assert num_prev_evts(motor, e.time) == e.index          # numPrevEvtsEtime
        assert num_prev_evts(motor, e.time + F(1, 10**9)) == e.index + 1
    assert num_prev_evts(motor, F(0)) == 0
    assert num_prev_evts(motor, F(10**6)) == len(motor)


def test_filters_are_latest_first(motor: list) -> None:
    got = filter_payloads_upto_index(MOTOR, motor, 3)
    assert [e.index for _, e in got] == [2, 1, 0]
    assert [p for p, _ in got] == [F(1), F(-1, 2), F(-1)]
    assert filter_payloads_upto_index(PSENSOR, motor, 3) == []
    t = motor[3].time
    assert filter_payloads_upto_time(MOTOR, motor, t) == got      # strictly before t


def test_last_payload_and_time(motor: list) -> None:
    assert last_payload_and_time(MOTOR, motor, F(0), F(0)) == (F(0), F(0))   # default at 0
    assert last_payload_and_time(MOTOR, motor, motor[1].time, F(0)) == (F(-1), motor[0].time)
    assert last_payload_and_time(MOTOR, motor, motor[1].time + 1, F(0)) == (F(-1, 2),
                                                                            motor[1].time)


def test_latest_and_prev_processed() -> None:
    ctrl = list(Trace(build_events(3)).at("ctrl"))
    assert [e.index for e in prev_processed_events(7, ctrl)] == [6, 3, 0]
    best = latest_evt(lambda e: e.is_send, ctrl)
    assert best is not None and best.index == 8
    assert latest_evt(lambda e: False, ctrl) is None


def test_min_delay_and_proc_out_msgs() -> None:
    msgs = [mk_delayed_mesg(MOTOR, F(1), d) for d in (F(0), F(1, 2), F(1, 3))]
    assert [min_delay_for_index(msgs, i) for i in range(3)] == [F(0), F(1, 2), F(5, 6)]
    with pytest.raises(InputError):
        min_delay_for_index(msgs, 3)
    ctrl = list(Trace(build_events(2)).at("ctrl"))
    assert proc_out_msgs(CONTROLLER, ctrl, 3) == [e.message for e in ctrl[4:6]]


def test_holds_upto_next_event(motor: list) -> None:
    lo, hi = motor[0].time, motor[1].time
    seen: list[F] = []

    def p(t: F, v: F) -> bool:
        seen.append(t)
        return v == 1

    assert holds_upto_next_event(p, lambda t: F(1), motor, 0, [F(0), lo + F(1, 100), hi + 1])
    assert seen == [lo, hi, lo + F(1, 100)]       # window end points and samples inside only
    assert not holds_upto_next_event(lambda t, v: t < hi, lambda t: t, motor, 0, [])
    assert not holds_upto_next_event(p, lambda t: F(1), motor, 99, [])
    # Last event: holds forever, so every later sample counts.
    assert not holds_upto_next_event(lambda t, v: t < 100, lambda t: t, motor, len(motor) - 1,
                                     [F(1000)])
