"""An in-process :class:`~roscert.ros.Transport`: the whole live stack (controller, driver, simulated
robot, monitor) in one process with no ROS, for tests, soaks and fault campaigns."""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from roscert.errors import InputError
from roscert.ros._runner import ReceiveInfo, RosData, TopicBinding


class MemoryTransport:
    """A message bus inside one process: ``publish`` calls every subscriber of the topic
    synchronously, in subscription order, on the publisher's thread — so each link is reliable and
    FIFO (spec §1.7) with a delivery delay of the callbacks' run time.

    ``identity`` is the sender receivers see (:attr:`ReceiveInfo.sender`). ``keep_published``
    bounds :attr:`published`, the log of ``(ros_name, data, publish_ns)`` kept for inspection: 0
    (the default, for long runs) keeps nothing, ``None`` everything, ``n`` the last ``n``."""

    def __init__(self, identity: str = "/mem", keep_published: int | None = 0) -> None:
        if keep_published is not None and (type(keep_published) is not int
                                           or keep_published < 0):
            raise InputError(f"keep_published must be None or an integer ≥ 0, got "
                             f"{keep_published!r}", field="keep_published",
                             allowed="None or an integer ≥ 0")
        self.identity = identity
        self.published: deque[tuple[str, dict[str, Any], int]] = deque(maxlen=keep_published)
        self._subs: dict[str, list[Callable[[RosData, ReceiveInfo], None]]] = {}
        self._seq: dict[str, int] = {}
        self._changed = threading.Condition()

    def now_ns(self) -> int:
        """``time.monotonic_ns()``, the clock every transport reports arrivals on."""
        return time.monotonic_ns()

    def advertise(self, binding: TopicBinding) -> None:
        with self._changed:
            self._seq.setdefault(binding.ros_name, 0)

    def publish(self, binding: TopicBinding, data: dict[str, Any]) -> int:
        """Deliver ``data`` to the topic's current subscribers; returns its sequence number."""
        with self._changed:
            seq = self._seq.get(binding.ros_name, 0)
            self._seq[binding.ros_name] = seq + 1
            subs = list(self._subs.get(binding.ros_name, ()))
        self.published.append((binding.ros_name, data, self.now_ns()))
        for cb in subs:
            cb(data, ReceiveInfo(self.identity, seq, self.now_ns()))
        return seq

    def deliver(self, ros_name: str, data: RosData, info: ReceiveInfo) -> None:
        """Hand ``data`` to the subscribers of ``ros_name`` as if another publisher had sent it,
        with ``info`` as given (an outside peer; a duplicate or a replay in a fault test)."""
        with self._changed:
            subs = list(self._subs.get(ros_name, ()))
        for cb in subs:
            cb(data, info)

    def subscribe(self, binding: TopicBinding,
                  callback: Callable[[RosData, ReceiveInfo], None]) -> None:
        with self._changed:
            self._subs.setdefault(binding.ros_name, []).append(callback)
            self._changed.notify_all()

    def subscriber_count(self, ros_name: str) -> int:
        """How many callbacks are subscribed to ``ros_name``."""
        with self._changed:
            return len(self._subs.get(ros_name, ()))

    def wait_for_subscribers(self, binding: TopicBinding, count: int, timeout: float) -> bool:
        """Block until ``count`` callbacks subscribe to ``binding`` (at most ``timeout`` s)."""
        with self._changed:
            return self._changed.wait_for(
                lambda: len(self._subs.get(binding.ros_name, ())) >= count, timeout)

    def close(self) -> None:
        """Forget every subscriber; idempotent."""
        with self._changed:
            self._subs.clear()
