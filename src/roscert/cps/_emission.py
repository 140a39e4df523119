"""Emission models of sensor devices: *when* a publishing device may or must send, given the
physics (spec §1.6: a device is a relation between its view of the physics and its local trace).

A device spec such as the train's ``ProximitySensor`` says which traces are admissible; to
*generate* one, the simulator asks the device's :class:`SensorEmission` for the window of its
next send, given its view of the physics as currently planned and its own past sends. The
simulator lets the plant pick a time in the window (exact rationals) and asks again after every
send and whenever the physics changes (e.g. the motor received a command, so the planned
velocity, hence every future distance, is different).

:class:`ZoneAlert` is the emission of the ``ProximitySensor`` pattern: while a scalar view is at
most (or at least) a level, send within ``max_delay`` of every such time.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Protocol, runtime_checkable

from roscert._checks import exact_rational
from roscert.errors import SpecError
from roscert.loe import Message, in_interval, interval_empty
from roscert.physics import PiecewisePolynomial

Q = Fraction


@dataclass(frozen=True)
class SendWindow:
    """The admissible times of a device's next send: the interval from ``lo`` to ``hi``
    (seconds; ``lo_open``/``hi_open`` exclude the ends), and the ``message`` sent — a
    :class:`~roscert.loe.Message`, or a function of the chosen send time returning one (a
    reading of the physics at that instant)."""

    lo: Fraction
    hi: Fraction
    message: Message | Callable[[Fraction], Message]
    lo_open: bool = True
    hi_open: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "lo", exact_rational(self.lo, "window.lo", SpecError))
        object.__setattr__(self, "hi", exact_rational(self.hi, "window.hi", SpecError))
        if interval_empty(self.lo, self.hi, self.lo_open, self.hi_open):
            raise SpecError(f"empty send window {self}", field="window",
                            allowed="lo < hi, or lo == hi with both ends closed")

    def message_at(self, t: Fraction) -> Message:
        """The message sent at time ``t`` (seconds)."""
        m = self.message
        return m if isinstance(m, Message) else m(t)

    def contains(self, t: Fraction) -> bool:
        return in_interval(t, self.lo, self.hi, self.lo_open, self.hi_open)

    def __str__(self) -> str:
        return f"{'(' if self.lo_open else '['}{self.lo}, {self.hi}{')' if self.hi_open else ']'}"


@runtime_checkable
class SensorEmission(Protocol):
    """When a publishing device sends (the generative side of its ``DeviceSemantics``).

    :meth:`next_send` gets the device's ``view`` of the physics (``DeviceView`` applied to the
    physics as planned so far — its future part may still change), the times of the device's
    sends so far (seconds, in order) and ``after``: the time from which the plan may change.
    It returns the window of the next send, or ``None`` when, under this physics, no further
    send is required or allowed. It must be a pure function of its arguments: the simulator
    calls it again whenever the physics changes and keeps a planned send whose window did not
    change.
    """

    def next_send(self, view: Any, sends: Sequence[Fraction], after: Fraction
                  ) -> SendWindow | None: ...


@dataclass(frozen=True)
class ZoneAlert:
    """The emission of an alert sensor (ROSCoq ``ProximitySensor alertDist maxDelay side``):
    for every rational ``t`` at which the view ``d`` (a :class:`PiecewisePolynomial` of degree
    ≤ 2, e.g. metres to a wall) is ``≤ level`` (``below=True``; ``≥ level`` with
    ``below=False``) there must be a send in ``(t, t + max_delay)``, and every send must have
    such a ``t``.

    The windows are greedy: with ``s`` the last send (0 before the first), ``t*`` the first time
    ``≥ s`` in the zone, the next send lies in ``(t*, t* + max_delay)`` — it covers every zone time
    up to itself, and ``t*`` justifies it. An irrational ``t*`` (a quadratic crossing) is
    bracketed by rationals ``[a, b]`` with ``b − a ≤ tolerance`` and the window shrunk to
    ``(b, a + max_delay)``. ``min_interval`` (seconds, ``< max_delay``) keeps consecutive sends
    that far apart, as a real sensor's sampling period does.
    """

    level: Fraction
    max_delay: Fraction
    message: Message | Callable[[Fraction], Message]
    below: bool = True
    min_interval: Fraction = Q(0)
    tolerance: Fraction = Q(1, 2**20)

    def __post_init__(self) -> None:
        for name in ("level", "max_delay", "min_interval", "tolerance"):
            object.__setattr__(self, name, exact_rational(getattr(self, name), name, SpecError))
        if self.max_delay <= 0:
            raise SpecError(f"max_delay must be > 0, got {self.max_delay}", field="max_delay",
                            allowed="rational > 0 (seconds)")
        if not 0 <= self.min_interval < self.max_delay:
            raise SpecError(f"min_interval {self.min_interval} leaves no room to send within "
                            f"max_delay {self.max_delay}", field="min_interval",
                            allowed=f"0 <= min_interval < {self.max_delay}")
        if not 0 < self.tolerance < self.max_delay:
            raise SpecError(f"tolerance must be in (0, max_delay), got {self.tolerance}",
                            field="tolerance", allowed=f"0 < tolerance < {self.max_delay}")

    def next_send(self, view: Any, sends: Sequence[Fraction], after: Fraction
                  ) -> SendWindow | None:
        if not isinstance(view, PiecewisePolynomial):
            raise SpecError(f"ZoneAlert needs a PiecewisePolynomial view, got "
                            f"{type(view).__name__}", field="view",
                            allowed="a DeviceView returning a signal")
        last = sends[-1] if sends else Q(0)
        if self.below:
            br = view.first_at_most(last, self.level, self.tolerance)
        else:
            br = view.first_at_least(last, self.level, self.tolerance)
        if br is None:
            return None
        a, b = br
        lo = max(b, last + self.min_interval) if sends else b
        return SendWindow(lo, a + self.max_delay, self.message, lo_open=True, hi_open=True)
