"""One wall-clock limit on a block of code, for inputs whose work the input itself sets (a
certificate's budgets, a fuzzed expression): ``SIGALRM`` raises in the main thread."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from types import FrameType


@contextlib.contextmanager
def time_limit(seconds: float | None, expired: Callable[[], BaseException]) -> Iterator[None]:
    """Run the block with ``expired()`` raised in it once ``seconds`` of wall time have passed
    (``None``: no limit). Only the main thread gets signals, so elsewhere there is no limit. The
    timer and the previous ``SIGALRM`` handler are restored on the way out."""
    if seconds is None or threading.current_thread() is not threading.main_thread():
        yield
        return

    def on_alarm(_sig: int, _frame: FrameType | None) -> None:
        raise expired()

    old = signal.signal(signal.SIGALRM, on_alarm)
    # one shot, not repeating: a repeat could land in the ``finally`` below before the timer is
    # cleared and keep raising in the caller. The price: an alarm that lands while a finaliser
    # (``__del__``) runs is swallowed by Python, and the block then runs on.
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
