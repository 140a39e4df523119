"""The window of recent events that the streaming checkers (``EventAxiomChecker``,
``ReliableDeliveryChecker``) look cause links up in, forgetting what is older than their
``horizon``."""

from __future__ import annotations

from collections import deque
from fractions import Fraction

from roscert.errors import InputError
from roscert.loe._core import Event, Loc

EVICT_EVERY = 256  # evict in batches; memory stays within the horizon plus this many events


def optional_seconds(value: Fraction | int | None, name: str) -> Fraction | None:
    """``value`` (seconds) as a ``Fraction`` if it is a rational ``>= 0``, ``None`` as is;
    otherwise an :class:`InputError` naming ``name``."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, Fraction)) or value < 0:
        raise InputError(f"{name} must be a rational >= 0, got {value!r}", field=name,
                         allowed="Fraction >= 0 (seconds) or None")
    return Fraction(value)


class EventWindow:
    """Events by ``(location, index)``. With a ``horizon`` (seconds), :meth:`add` reports every
    :data:`EVICT_EVERY` additions that :meth:`evict` is due, which forgets the events older than
    the latest time seen minus ``horizon``; with ``None`` every event is kept."""

    __slots__ = ("events", "horizon", "_order", "_fed")

    def __init__(self, horizon: Fraction | None) -> None:
        self.events: dict[tuple[Loc, int], Event] = {}
        self.horizon = horizon
        # (time numerator, time denominator, key, event) in order of addition
        self._order: deque[tuple[int, int, tuple[Loc, int], Event]] = deque()
        self._fed = 0

    def add(self, key: tuple[Loc, int], e: Event, tn: int, td: int, *,
            keep_first: bool) -> bool:
        """Remember ``e`` (at time ``tn / td``) under ``key``; a repeated key keeps the first event
        if ``keep_first``, else the new one. Returns whether :meth:`evict` is due."""
        if keep_first:
            if self.events.setdefault(key, e) is not e:
                return False
        else:
            self.events[key] = e
        if self.horizon is None:
            return False
        self._order.append((tn, td, key, e))
        self._fed += 1
        return self._fed % EVICT_EVERY == 0

    def evict(self, latest: Fraction) -> tuple[int, int]:
        """Forget the events before ``latest − horizon`` (``latest``: the latest time seen,
        seconds); returns that cut-off as an integer pair ``(numerator, denominator)``."""
        assert self.horizon is not None
        cn, cd = (latest - self.horizon).as_integer_ratio()
        order, events = self._order, self.events
        while order:
            tn, td, key, ev = order[0]
            if not tn * cd < cn * td:
                break
            order.popleft()
            if events.get(key) is ev:
                del events[key]
        return cn, cd
