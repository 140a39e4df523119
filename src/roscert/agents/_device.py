"""Device (hardware-agent) specs and their set-valued envelopes (spec §1.1, §1.6).

A ROSCoq *device* (``Device``, ``DeviceSemantics view dev``) is a relation between the evolution of
the physical quantities it sees (``DeviceView``: physics -> ``PhysQ``) and its local trace
(``localEvts``). roscert keeps that relation in two forms, both provided by a :class:`DeviceSpec`:

* ``check(physics, local_events)`` — the relation on one concrete run: the list of ways the run
  breaks it (empty = the spec holds on that run, a **checked** claim);
* ``envelope(local_events)`` — the *set* of behaviours the spec allows, as explicit bounds the
  simulator's plants sample from (nominal / random / adversarial) and the verifier integrates.

The envelope here is the one every velocity-like actuator spec of ROSCoq uses: a sequence of
``changesTo(f, tm, t, v, R, ε)`` phases (spec §1.1). ``changesTo`` says: there is a rational ``tr``
with ``tm ≤ tr ≤ tm + R`` such that ``|f(s) − v| ≤ ε`` on ``[tr, t]`` and
``between(f(s), f(tm), v, ε)`` on ``[tm, tr]``, where
``between(b, a, c, ε) ⇔ min(a, c − ε) ≤ b ≤ max(a, c + ε)``. An :class:`EnvelopePhase` records one
such command; a :class:`VelocityEnvelope` records one signal's initial value and its phases.
Event times may be uncertain (the verifier works with delivery-delay and jitter bounds), so a phase
starts and ends in a closed time interval rather than at a point.

This module does no I/O and knows nothing about concrete physics types: ``physics`` is whatever the
device's view reads (e.g. a ``roscert.physics`` signal record). Checking ``changesTo`` itself on a
concrete signal belongs to ``roscert.physics``; this module only describes the allowed sets.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Protocol, runtime_checkable

from roscert._checks import exact_rational
from roscert.errors import SpecError
from roscert.loe import Event, Violation


@dataclass(frozen=True, slots=True)
class QInterval:
    """A closed interval ``[lo, hi]`` of exact rationals (a time in seconds, or a signal value in
    the signal's unit, e.g. m/s or rad/s)."""

    lo: Fraction
    hi: Fraction

    def __post_init__(self) -> None:
        object.__setattr__(self, "lo", exact_rational(self.lo, "interval.lo", SpecError))
        object.__setattr__(self, "hi", exact_rational(self.hi, "interval.hi", SpecError))
        if self.lo > self.hi:
            raise SpecError(f"empty interval [{self.lo}, {self.hi}]", field="interval",
                            allowed="lo <= hi")

    @staticmethod
    def point(q: Fraction | int) -> QInterval:
        """The degenerate interval ``[q, q]``."""
        return QInterval(Fraction(q), Fraction(q))

    @staticmethod
    def coerce(value: QInterval | Fraction | int, name: str) -> QInterval:
        """``value`` itself if already an interval, else the point interval of the rational."""
        if isinstance(value, QInterval):
            return value
        return QInterval.point(exact_rational(value, name, SpecError))

    def contains(self, q: Fraction | int) -> bool:
        return self.lo <= q <= self.hi

    def hull(self, other: QInterval) -> QInterval:
        """The smallest interval containing both."""
        return QInterval(min(self.lo, other.lo), max(self.hi, other.hi))

    @property
    def width(self) -> Fraction:
        return self.hi - self.lo

    def __str__(self) -> str:
        return f"[{self.lo}, {self.hi}]"


@dataclass(frozen=True, slots=True)
class EnvelopePhase:
    """One ``changesTo(f, tm, t, v, R, ε)`` phase of an actuated signal ``f`` (spec §1.1).

    * ``start`` — the command time ``tm`` (seconds; the receive event at the device), an interval
      because event times may be uncertain; a concrete run gives a point interval;
    * ``end`` — the time ``t`` up to which the phase governs (the next command's time), an interval,
      or ``None`` if no later command exists (the phase then holds forever);
    * ``before`` — ``f(tm)``, the signal's value at the command time (a point on a concrete run, an
      interval when only bounds are known; a rational is accepted and made a point interval);
    * ``target`` — ``v``, the commanded value; ``eps`` — ``ε ≥ 0``, the accuracy (e.g. ROSCoq's
      ``motorPrec``); ``reaction_time`` — ``R ≥ 0`` (``reacTime``), seconds.

    During ``[tm, tm + R]`` the signal lies in ``[min(f(tm), v − ε), max(f(tm), v + ε)]``; from the
    (unknown) instant ``tr ≤ tm + R`` at which it first reaches ``ε`` of ``v`` on, it stays within
    ``ε`` of ``v``. :meth:`bounds_at` gives the point-wise tube of that set (sound, hence an
    over-approximation: it forgets that once inside the ``ε`` band the signal stays there).
    """

    start: QInterval
    end: QInterval | None
    before: QInterval
    target: Fraction
    eps: Fraction
    reaction_time: Fraction

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", QInterval.coerce(self.start, "phase.start"))
        if self.end is not None:
            object.__setattr__(self, "end", QInterval.coerce(self.end, "phase.end"))
        object.__setattr__(self, "before", QInterval.coerce(self.before, "phase.before"))
        object.__setattr__(self, "target", exact_rational(self.target, "phase.target", SpecError))
        object.__setattr__(self, "eps", exact_rational(self.eps, "phase.eps", SpecError))
        object.__setattr__(self, "reaction_time",
                           exact_rational(self.reaction_time, "phase.reaction_time", SpecError))
        if self.eps < 0:
            raise SpecError(f"phase.eps must be >= 0, got {self.eps}", field="phase.eps",
                            allowed="rational >= 0")
        if self.reaction_time < 0:
            raise SpecError(f"phase.reaction_time must be >= 0, got {self.reaction_time}",
                            field="phase.reaction_time", allowed="rational >= 0 (seconds)")
        if self.start.lo < 0:
            raise SpecError(f"phase.start must be >= 0, got {self.start}", field="phase.start",
                            allowed="times >= 0 (seconds)")
        if self.end is not None and self.end.hi < self.start.lo:
            raise SpecError(f"phase ends {self.end} before it starts {self.start}",
                            field="phase.end", allowed=f">= {self.start.lo}")

    def may_be_active(self, s: Fraction) -> bool:
        """Whether, for some admissible event timing, this phase governs the signal at time ``s``."""
        return self.start.lo <= s and (self.end is None or s <= self.end.hi)

    def surely_active(self, s: Fraction) -> bool:
        """Whether this phase governs at ``s`` for every admissible event timing."""
        return self.start.hi <= s and (self.end is None or s <= self.end.lo)

    def settled_by(self) -> Fraction:
        """The latest instant ``tm + R`` (over the start interval) after which the signal is surely
        within ``eps`` of ``target`` while the phase lasts."""
        return self.start.hi + self.reaction_time

    def transition_bounds(self) -> QInterval:
        """The values allowed during the reaction window: ``between(·, f(tm), v, ε)`` hulled over the
        possible ``f(tm)``."""
        return QInterval(min(self.before.lo, self.target - self.eps),
                         max(self.before.hi, self.target + self.eps))

    def settled_bounds(self) -> QInterval:
        """``[v − ε, v + ε]``, the values allowed once the reaction is over."""
        return QInterval(self.target - self.eps, self.target + self.eps)

    def bounds_at(self, s: Fraction) -> QInterval:
        """Point-wise bounds on ``f(s)`` if this phase governs at ``s`` (caller checks activity)."""
        if s >= self.settled_by():
            return self.settled_bounds()
        return self.transition_bounds()


@dataclass(frozen=True, slots=True)
class VelocityEnvelope:
    """The allowed behaviours of one actuated signal (e.g. the iCreate's linear velocity, m/s):
    ``initial`` is its value before the first command (an interval; ROSCoq's motor specs start
    from a known value, e.g. ``initialVel = 0``), then ``phases`` in command order.

    :meth:`bounds_at` is the point-wise tube used by the verifier and the plants; an adversarial
    plant picks signals on the tube's faces, the verifier integrates its extremes.
    """

    signal: str
    initial: QInterval
    phases: tuple[EnvelopePhase, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "initial", QInterval.coerce(self.initial, "envelope.initial"))
        object.__setattr__(self, "phases", tuple(self.phases))
        for i in range(1, len(self.phases)):
            if self.phases[i].start.lo < self.phases[i - 1].start.lo:
                raise SpecError(f"envelope {self.signal!r}: phase {i} starts before phase {i - 1}",
                                field="envelope.phases", allowed="phases in command order")

    def bounds_at(self, s: Fraction) -> QInterval:
        """Bounds on the signal's value at time ``s`` (seconds) over every admissible timing: the
        hull of the bounds of every phase that may govern at ``s``, and of ``initial`` while the
        first command may not yet have arrived."""
        s = exact_rational(s, "time", SpecError)
        out: QInterval | None = None
        if not self.phases or s < self.phases[0].start.hi:
            out = self.initial
        for ph in self.phases:
            if ph.start.lo > s:
                break
            if ph.may_be_active(s):
                b = ph.bounds_at(s)
                out = b if out is None else out.hull(b)
        if out is None:
            # Every phase that started has surely ended before s only if the ends overlap the next
            # starts badly; that is an ill-formed envelope, not an empty set of behaviours.
            raise SpecError(f"envelope {self.signal!r} has a gap at time {s}",
                            field="envelope.phases", allowed="each phase ends where the next starts")
        return out

    def breakpoints(self) -> list[Fraction]:
        """The sorted times at which :meth:`bounds_at` may change: every phase's start and end
        interval bounds and its settle time ``start.hi + R``. Between consecutive breakpoints the
        bounds are constant, so an integrator may treat each sub-interval exactly."""
        pts: set[Fraction] = {Fraction(0)}
        for ph in self.phases:
            pts.update((ph.start.lo, ph.start.hi, ph.settled_by()))
            if ph.end is not None:
                pts.update((ph.end.lo, ph.end.hi))
        return sorted(pts)


DeviceEnvelope = Mapping[str, VelocityEnvelope]
"""A device's envelope: one :class:`VelocityEnvelope` per actuated signal name
(e.g. ``{"linear": …, "angular": …}`` for the iCreate's ``HwAgent``)."""


@runtime_checkable
class DeviceSpec(Protocol):
    """A hardware-agent specification (ROSCoq ``Device`` / ``DeviceSemantics``, e.g. the iCreate's
    ``HwAgent`` or the train's ``SlowMotorQ`` and ``ProximitySensor``).

    ``physics`` is the device's view of the system's physics (ROSCoq ``DeviceView``), e.g. a record
    of signals over time; ``local_events`` is its location's trace (``localEvts``) in index order.
    """

    def check(self, physics: Any, local_events: Sequence[Event]) -> list[Violation]:
        """The violations of the spec on one concrete run (empty list = the spec holds)."""
        ...

    def envelope(self, local_events: Sequence[Event]) -> DeviceEnvelope:
        """The set of physical behaviours the spec allows given the device's trace, one
        :class:`VelocityEnvelope` per actuated signal (empty mapping for pure sensors)."""
        ...
