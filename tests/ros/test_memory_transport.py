"""The in-process transport: synchronous FIFO delivery, sequence numbers, a bounded log, real
waiting for subscribers, outside deliveries."""

from __future__ import annotations

import threading
import time
from fractions import Fraction
from typing import Any

import pytest

from roscert.errors import InputError
from roscert.loe import Topic
from roscert.ros import MemoryTransport, ReceiveInfo, TopicBinding

T = Topic("T", int)
B = TopicBinding(T, "/t", "std_msgs/Int64", lambda p: {"data": p}, lambda d: int(d["data"]))


def test_publish_delivers_in_order_with_sequence_numbers() -> None:
    bus = MemoryTransport("/me", keep_published=None)
    got: list[tuple[Any, ReceiveInfo]] = []
    bus.subscribe(B, lambda d, i: got.append((d, i)))
    assert [bus.publish(B, {"data": k}) for k in range(4)] == [0, 1, 2, 3]
    assert [d["data"] for d, _ in got] == [0, 1, 2, 3]
    assert [(i.sender, i.seq) for _, i in got] == [("/me", k) for k in range(4)]
    assert [n for n, _, _ in bus.published] == ["/t"] * 4


def test_log_is_bounded() -> None:
    assert len(MemoryTransport().published) == 0
    none = MemoryTransport()
    last2 = MemoryTransport(keep_published=2)
    for k in range(10):
        none.publish(B, {"data": k})
        last2.publish(B, {"data": k})
    assert len(none.published) == 0
    assert [d["data"] for _, d, _ in last2.published] == [8, 9]
    for bad in (-1, Fraction(1, 2), True):
        with pytest.raises(InputError, match="keep_published"):
            MemoryTransport(keep_published=bad)  # type: ignore[arg-type]


def test_wait_for_subscribers_waits_for_a_late_subscriber() -> None:
    bus = MemoryTransport()
    assert not bus.wait_for_subscribers(B, 1, 0.01)
    late = threading.Timer(0.05, lambda: bus.subscribe(B, lambda d, i: None))
    late.start()
    t0 = time.monotonic()
    assert bus.wait_for_subscribers(B, 1, 5.0)
    assert time.monotonic() - t0 < 4.0 and bus.subscriber_count("/t") == 1
    late.join()


def test_deliver_is_an_outside_publisher_and_close_forgets_subscribers() -> None:
    bus = MemoryTransport()
    got: list[ReceiveInfo] = []
    bus.subscribe(B, lambda d, i: got.append(i))
    bus.deliver("/t", {"data": 1}, ReceiveInfo("/peer", 7, 0))
    bus.deliver("/other", {"data": 1}, ReceiveInfo("/peer", 8, 0))
    assert got == [ReceiveInfo("/peer", 7, 0)]
    bus.close()
    bus.close()
    bus.publish(B, {"data": 2})
    assert len(got) == 1 and bus.subscriber_count("/t") == 0
