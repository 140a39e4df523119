"""The transport-agnostic runner core on an in-memory transport (the ROS back ends are tested
against a real roscore in test_ros1.py)."""

from __future__ import annotations

import os
import threading
import time
from fractions import Fraction
from typing import Any

import pytest

from roscert.agents import PureHandler, SoftwareAgent
from roscert.errors import SpecError
from roscert.loe import EventKind, Topic
from roscert.ros import MemoryTransport
from roscert.ros._runner import (
    Clock,
    NodeRunner,
    Scheduler,
    TopicBinding,
    TraceRecorder,
    sleep_holding_gil,
)

IN = Topic("IN", int)
OUT = Topic("OUT", int)


def _int_binding(topic: Topic, name: str) -> TopicBinding:
    return TopicBinding(topic, name, "std_msgs/Int64", lambda p: {"data": p},
                        lambda d: int(d["data"]))


def _agent(program: Any, proc_time: Fraction = Fraction(0)) -> SoftwareAgent[None]:
    return SoftwareAgent(PureHandler(IN, OUT, program), None, (IN,), (OUT,), proc_time,
                         Fraction(1, 100))


def test_cumulative_delays_and_trace() -> None:
    tr = MemoryTransport()
    delays = [Fraction(1, 100), Fraction(2, 100), Fraction(0), Fraction(3, 100)]
    agent = _agent(lambda x: [(d, x + i) for i, d in enumerate(delays)], Fraction(1, 200))
    rec = TraceRecorder(Clock(tr.now_ns))
    runner = NodeRunner(agent, tr, [_int_binding(IN, "/in"), _int_binding(OUT, "/out")],
                        recorder=rec)
    tr.publish(_int_binding(IN, "/in"), {"data": 7})
    assert runner.wait_idle(2.0)
    runner.close()
    evs = list(rec.trace().at("SWNODE"))
    assert [e.kind for e in evs] == [EventKind.RECEIVE] + [EventKind.SEND] * 4
    assert [e.message.payload for e in evs[1:]] == [7, 8, 9, 10]
    assert [e.start_index for e in evs[1:]] == [0, 1, 2, 3]
    assert all(e.cause == evs[0].ref for e in evs[1:])
    t0 = evs[0].time
    acc = Fraction(0)
    for e, d in zip(evs[1:], delays, strict=True):
        acc += d
        want = t0 + Fraction(1, 200) + acc
        # cumulative from the end of processing, within 2 ms even on a loaded machine
        assert abs(e.time - want) < Fraction(2, 1000), (e.time, want)
        assert e.time >= want - Fraction(1, 10**6)


def test_receives_queue_behind_pending_sends() -> None:
    tr = MemoryTransport()
    agent = _agent(lambda x: [(Fraction(2, 100), x)])
    b_in = _int_binding(IN, "/in")
    runner = NodeRunner(agent, tr, [b_in, _int_binding(OUT, "/out")])
    tr.publish(b_in, {"data": 1})
    tr.publish(b_in, {"data": 2})
    assert runner.wait_idle(2.0)
    runner.close()
    evs = list(runner.recorder.trace().at("SWNODE"))
    assert [(e.kind, e.message.payload) for e in evs] == [
        (EventKind.RECEIVE, 1), (EventKind.SEND, 1), (EventKind.RECEIVE, 2), (EventKind.SEND, 2)]
    # the second receive is dequeued only after the first block's send
    assert evs[2].time >= evs[1].time
    assert evs[3].time - evs[2].time >= Fraction(2, 100) - Fraction(1, 10**6)
    # receives carry the wire key of the test peer's publications, which this recorder did not
    # record as sends: cause stays None, the sender is kept
    info = runner.recorder.receive_info(evs[2].ref)
    assert info is not None and info.sender == "/mem" and info.seq == 1


def test_receive_cause_links_to_recorded_send() -> None:
    tr = MemoryTransport()
    rec = TraceRecorder(Clock(tr.now_ns))
    mid = Topic("MID", int)
    first = SoftwareAgent(PureHandler(IN, mid, lambda x: [(Fraction(0), x * 2)]), None, (IN,),
                          (mid,), Fraction(0), Fraction(1, 100))
    second = SoftwareAgent(PureHandler(mid, OUT, lambda x: [(Fraction(0), x + 1)]), None,
                           (mid,), (OUT,), Fraction(0), Fraction(1, 100))
    b_in, b_mid, b_out = (_int_binding(IN, "/in"), _int_binding(mid, "/mid"),
                          _int_binding(OUT, "/out"))
    r1 = NodeRunner(first, tr, [b_in, b_mid], loc="A", recorder=rec)
    r2 = NodeRunner(second, tr, [b_mid, b_out], loc="B", recorder=rec)
    tr.publish(b_in, {"data": 5})
    deadline = time.monotonic() + 2
    while len(rec.events()) < 4 and time.monotonic() < deadline:
        time.sleep(0.001)
    r1.close()
    r2.close()
    trace = rec.trace()
    a_send = trace.at("A")[1]
    b_recv = trace.at("B")[0]
    assert b_recv.cause == a_send.ref
    assert trace.at("B")[1].message.payload == 11


def test_handler_exception_calls_on_failure() -> None:
    tr = MemoryTransport()
    failures: list[BaseException] = []

    def boom(x: int) -> list[tuple[Fraction, int]]:
        raise ValueError("bad input")

    b_in = _int_binding(IN, "/in")
    runner = NodeRunner(_agent(boom), tr, [b_in, _int_binding(OUT, "/out")],
                        on_failure=failures.append)
    tr.publish(b_in, {"data": 1})
    deadline = time.monotonic() + 2
    while not failures and time.monotonic() < deadline:
        time.sleep(0.001)
    runner.close()
    assert isinstance(runner.failed, ValueError) and failures == [runner.failed]


def test_missing_binding_is_spec_error() -> None:
    with pytest.raises(SpecError, match="OUT"):
        NodeRunner(_agent(lambda x: []), MemoryTransport(), [_int_binding(IN, "/in")])


def test_scheduler_orders_by_due_time() -> None:
    sched = Scheduler()
    got: list[tuple[str, int, int]] = []
    now = time.monotonic_ns()
    for name, off in [("c", 30), ("a", 10), ("b", 20)]:
        due = now + off * 1_000_000
        sched.call_at(due, lambda t, n=name, d=due: got.append((n, d, t)))
    deadline = time.monotonic() + 2
    while len(got) < 3 and time.monotonic() < deadline:
        time.sleep(0.005)
    sched.stop()
    assert [g[0] for g in got] == ["a", "b", "c"]
    # never early; how late is benchmarks/ros.py's business (a loaded machine adds milliseconds),
    # so only a gross bound here: the task ran, not the deadline loop's timeout
    assert all(0 <= t - d < 500_000_000 for _, d, t in got)


def test_scheduler_never_runs_a_task_early() -> None:
    sched = Scheduler(spin_ns=1_000_000)
    got: list[tuple[int, int]] = []
    now = time.monotonic_ns()
    for k in range(20):
        due = now + 2_000_000 + k * 700_000
        sched.call_at(due, lambda t, d=due: got.append((d, t)))
    deadline = time.monotonic() + 2
    while len(got) < 20 and time.monotonic() < deadline:
        time.sleep(0.005)
    sched.stop()
    assert len(got) == 20 and all(t >= d for d, t in got)


def test_sleep_holding_gil_keeps_other_threads_out() -> None:
    stamps: list[int] = []
    stop = threading.Event()

    def spin() -> None:  # a Python thread that runs whenever it can get the GIL
        while not stop.is_set():
            stamps.append(time.monotonic_ns())

    th = threading.Thread(target=spin)
    th.start()
    try:
        while not stamps:
            time.sleep(0.001)
        t0 = time.monotonic_ns()
        sleep_holding_gil(20_000_000)
        t1 = time.monotonic_ns()
        time.sleep(0.02)
    finally:
        stop.set()
        th.join()
    assert t1 - t0 >= 20_000_000
    # it never ran during the 20 ms sleep (it may run once the call returns: a GIL drop request
    # it made meanwhile is honoured there), but it did run before and after
    assert not [t for t in stamps if t0 < t < t0 + 20_000_000]
    assert any(t < t0 for t in stamps) and any(t > t1 for t in stamps)


def test_scheduler_margin_adapts_to_measured_wakeups() -> None:
    sched = Scheduler(spin_ns=2_000_000)
    assert sched.margin_ns == 2_000_000  # starts at the cap
    done = threading.Event()
    now = time.monotonic_ns()
    for k in range(48):  # 48 timed wake-ups, 3 ms apart
        sched.call_at(now + (k + 1) * 3_000_000, (lambda t: done.set()) if k == 47
                      else (lambda t: None))
    assert done.wait(3)
    late = sched.wake_lateness_ns()
    margin = sched.margin_ns
    sched.stop()
    assert len(late) >= 32
    m = 16 * (len(late) // 16)  # the margin was last recomputed at the m-th sample
    s = sorted(late[:m])
    assert margin == min(2_000_000, s[(99 * (m - 1)) // 100] + 50_000)
    assert 50_000 <= margin <= 2_000_000


def test_scheduler_realtime_policy_is_what_the_os_reports() -> None:
    sched = Scheduler(realtime=True)
    try:
        tid = sched._thread.native_id
        assert tid is not None
        os_policy = os.sched_getscheduler(tid)
    finally:
        sched.stop()
    assert sched.policy in ("SCHED_FIFO", "SCHED_OTHER")
    assert (os_policy == os.SCHED_FIFO) == (sched.policy == "SCHED_FIFO")
    plain = Scheduler()
    try:
        tid = plain._thread.native_id
        assert tid is not None and os.sched_getscheduler(tid) == os.SCHED_OTHER
    finally:
        plain.stop()
    assert plain.policy == "SCHED_OTHER"


class PreparingMemoryTransport(MemoryTransport):
    """A MemoryTransport that builds its wire message ahead (PreparingTransport)."""

    def __init__(self) -> None:
        super().__init__(keep_published=None)
        self.prepared_at: list[int] = []

    def prepare(self, binding: TopicBinding, data: dict[str, Any]) -> Any:
        self.prepared_at.append(self.now_ns())
        return ("wire", dict(data))

    def publish_prepared(self, binding: TopicBinding, prepared: Any) -> int:
        tag, data = prepared
        assert tag == "wire"
        return self.publish(binding, data)


def test_runner_prepares_ahead_and_records_publish_begin() -> None:
    tr = PreparingMemoryTransport()
    delays = [Fraction(20, 1000), Fraction(10, 1000)]
    agent = _agent(lambda x: [(d, x + i) for i, d in enumerate(delays)])
    b_in = _int_binding(IN, "/in")
    runner = NodeRunner(agent, tr, [b_in, _int_binding(OUT, "/out")])
    tr.publish(b_in, {"data": 3})
    assert runner.wait_idle(2.0)
    runner.close()
    assert [p[1] for p in tr.published if p[0] == "/out"] == [{"data": 3}, {"data": 4}]
    assert len(runner.sends) == 2 and len(tr.prepared_at) == 2
    for s, prepared in zip(runner.sends, tr.prepared_at, strict=True):
        assert prepared < s.requested_ns - 5_000_000  # built when the block was scheduled
        assert s.requested_ns <= s.actual_ns <= s.returned_ns
        assert s.event.time == runner.recorder.clock.to_time(s.actual_ns)


def test_tune_for_timing_sets_switch_interval_and_freezes_gc() -> None:
    import gc
    import sys

    from roscert.errors import InputError
    from roscert.ros import tune_for_timing

    old = sys.getswitchinterval()
    try:
        tune_for_timing(0.001)
        assert sys.getswitchinterval() == pytest.approx(0.001)
        assert gc.get_freeze_count() > 0
        with pytest.raises(InputError) as err:
            tune_for_timing(0.0)
        assert err.value.field == "switch_interval"
    finally:
        sys.setswitchinterval(old)
        gc.unfreeze()
