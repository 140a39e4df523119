"""TRUSTED (``PeriodicSensor``'s numbers and ``samples``, read by the closed-loop rule) — parts
of sampled-data feedback loops: a periodic sensor device spec and a controller timer.

:class:`PeriodicSensor` is the device spec of a sensor that *samples* a quantity of the physics
every ``period`` seconds and publishes each reading within ``delay`` of its sampling instant, off
by at most ``error`` (e.g. a wheel-odometry or range node publishing at 10 Hz). It is a
:class:`~roscert.agents.DeviceSpec` (``check`` decides it on one run, ``envelope`` is empty: a
sensor actuates nothing) and a :class:`~roscert.cps.SensorEmission` (the simulator generates its
sends); ``roscert.verify``'s closed-loop rule reads its numbers.

:func:`controller_timer` is a controller's timer (a ROS ``Timer``/``create_timer``): an external
agent that wakes a software agent every ``period`` seconds, each tick within ``jitter`` of its due
time (the ``timingAcc`` of ``SwSemantics``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from roscert._checks import exact_rational
from roscert.agents import QInterval
from roscert.cps._emission import SendWindow
from roscert.cps._parts import ExternalAgent, ExternalSend
from roscert.errors import SpecError
from roscert.loe import Event, Topic, Violation, mk_imm_mesg
from roscert.physics import PiecewisePolynomial

__all__ = ["PeriodicSensor", "controller_timer"]

Q = Fraction


def _same(reading: Any) -> Any:
    return reading


@dataclass(frozen=True)
class PeriodicSensor:
    """A periodic sensor (a ROSCoq ``Device`` that only sends): it samples ``measure(physics)``
    (a :class:`~roscert.physics.PiecewisePolynomial` of time, e.g. ``lambda p: p.x``, metres) at
    the instants ``t_i = start + i·period`` (seconds) up to ``until`` and sends reading ``i`` on
    ``topic`` at a time in ``t_i + delay`` (``delay`` a :class:`~roscert.agents.QInterval`,
    seconds ≥ 0) with payload ``payload(r)``, where the reading ``r`` is a rational with
    ``|r − measure(physics)(t_i)| ≤ error``.

    * ``period`` > 0 and ``delay.hi < period`` (readings are sent in sampling order);
    * ``start`` — the first sampling instant, default ``period`` (> 0: events follow ``minGap``);
    * ``until`` — the mission's end: no sample after it (a finite run, as the simulator and the
      verifier's horizon need);
    * ``payload`` — reading → message payload (default: the reading itself, a rational); it must
      be generic over the number type (the verifier calls it on intervals of readings);
    * ``reading_of`` — payload → reading, for :meth:`check` (default: the payload itself).

    The simulator's readings are the quantity plus ``bias`` (default 0) on a grid of ``error/4``
    (a sensor's resolution); :meth:`emission` gives the same spec with readings off by a chosen
    ``bias`` (``|bias| ≤ error``), e.g. for an adversarial run."""

    topic: Topic
    measure: Callable[[Any], PiecewisePolynomial]
    period: Fraction
    delay: QInterval
    error: Fraction
    until: Fraction
    start: Fraction | None = None
    payload: Callable[[Any], Any] = _same
    reading_of: Callable[[Any], Any] = _same
    bias: Fraction = field(default=Q(0))

    def __post_init__(self) -> None:
        for name in ("period", "error", "until", "bias"):
            object.__setattr__(self, name, exact_rational(getattr(self, name),
                                                          f"sensor.{name}", SpecError))
        if self.start is None:
            object.__setattr__(self, "start", self.period)
        object.__setattr__(self, "start", exact_rational(self.start, "sensor.start", SpecError))
        object.__setattr__(self, "delay", QInterval.coerce(self.delay, "sensor.delay"))
        if self.period <= 0:
            raise SpecError(f"sensor.period must be > 0, got {self.period}",
                            field="sensor.period", allowed="rational > 0 (seconds)")
        if self.delay.lo < 0 or self.delay.hi >= self.period:
            raise SpecError(f"sensor.delay {self.delay} with period {self.period}",
                            field="sensor.delay", allowed=f"0 <= lo <= hi < {self.period} s")
        if self.error < 0:
            raise SpecError(f"sensor.error must be >= 0, got {self.error}", field="sensor.error",
                            allowed="rational >= 0 (units of the reading)")
        assert self.start is not None
        if self.start <= 0:
            raise SpecError(f"sensor.start must be > 0, got {self.start}", field="sensor.start",
                            allowed="rational > 0 (seconds)")
        if self.until < self.start:
            raise SpecError(f"sensor.until {self.until} is before the first sample {self.start}",
                            field="sensor.until", allowed=f">= {self.start} s")
        if abs(self.bias) > self.error:
            raise SpecError(f"sensor.bias {self.bias} exceeds the error bound {self.error}",
                            field="sensor.bias", allowed=f"|bias| <= {self.error}")

    @property
    def first(self) -> Fraction:
        """The first sampling instant (seconds)."""
        assert self.start is not None
        return self.start

    def samples(self) -> list[Fraction]:
        """Every sampling instant ``t_i`` (seconds), in order."""
        n = int((self.until - self.first) / self.period)
        return [self.first + i * self.period for i in range(n + 1)]

    def emission(self, bias: Fraction | int) -> PeriodicSensor:
        """This sensor with simulated readings off by ``bias`` (the same spec: ``check`` is
        unchanged)."""
        return PeriodicSensor(self.topic, self.measure, self.period, self.delay, self.error,
                              self.until, self.start, self.payload, self.reading_of, Q(bias))

    # -- DeviceSpec ------------------------------------------------------------------------
    def envelope(self, local_events: Sequence[Event]) -> dict[str, Any]:
        """A sensor actuates nothing: the empty mapping."""
        return {}

    def check(self, physics: Any, local_events: Sequence[Event]) -> list[Violation]:
        """The violations of the spec on one complete run (``physics`` is the device's view, by
        default the whole physics)."""
        out: list[Violation] = []
        signal = self.measure(physics)
        ts = self.samples()
        sends = [e for e in local_events if e.is_send]
        for e in local_events:
            if not e.is_send or e.message.topic != self.topic:
                out.append(Violation("PeriodicSensor.onlySends", (e.ref,),
                                     f"a periodic sensor only sends on {self.topic.name}"))
        for i, e in enumerate(sends):
            if i >= len(ts):
                out.append(Violation("PeriodicSensor.count", (e.ref,),
                                     f"send {i} is extra: only {len(ts)} sampling instants up to "
                                     f"{self.until} s"))
                continue
            t = ts[i]
            if not (t + self.delay.lo <= e.time <= t + self.delay.hi):
                out.append(Violation("PeriodicSensor.delay", (e.ref,),
                                     f"reading {i} (sampled at {t} s) sent at {e.time} s, "
                                     f"allowed [{t + self.delay.lo}, {t + self.delay.hi}] s"))
            r = self.reading_of(e.message.payload)
            if not isinstance(r, Fraction | int) or isinstance(r, bool):
                out.append(Violation("PeriodicSensor.error", (e.ref,),
                                     f"reading {i} is {r!r}, not an exact rational"))
                continue
            true = signal(t)
            if abs(Q(r) - true) > self.error:
                out.append(Violation("PeriodicSensor.error", (e.ref,),
                                     f"reading {i} = {r} but the quantity at {t} s is {true}: "
                                     f"off by more than {self.error}"))
        if len(sends) < len(ts):
            out.append(Violation("PeriodicSensor.count", (),
                                 f"only {len(sends)} of {len(ts)} readings were sent"))
        return out

    def _quantised(self, true: Fraction) -> Fraction:
        """The simulated reading of ``true``: ``true + bias`` on the grid of ``error/4`` (a real
        sensor's finite resolution; it also keeps a feedback loop's exact rationals short),
        rounded towards ``true`` so it stays within ``error``."""
        r = true + self.bias
        if self.error == 0:
            return r
        res = self.error / 4
        k = r / res
        n = math.floor(k) if self.bias > 0 else math.ceil(k) if self.bias < 0 else round(k)
        return n * res

    # -- SensorEmission --------------------------------------------------------------------
    def next_send(self, view: Any, sends: Sequence[Fraction], after: Fraction
                  ) -> SendWindow | None:
        """Reading ``len(sends)``: sent in ``t_i + delay`` with the quantity at ``t_i`` plus
        ``bias``; ``None`` after ``until``."""
        i = len(sends)
        t = self.first + i * self.period
        if t > self.until:
            return None
        r = self._quantised(self.measure(view)(t))
        msg = mk_imm_mesg(self.topic, self.payload(r))
        return SendWindow(t + self.delay.lo, t + self.delay.hi, msg, lo_open=False,
                          hi_open=False)


def controller_timer(topic: Topic, period: Fraction | int, jitter: Fraction | int,
                     until: Fraction | int, *, start: Fraction | int | None = None
                     ) -> ExternalAgent:
    """A controller timer (ROS ``Timer``): tick ``i`` (payload ``i``) is sent on ``topic`` at a
    time within ``jitter`` (seconds, ≥ 0, < ``period/2``) of ``start + i·period`` (default
    ``start = period``) for every due time up to ``until`` (seconds). Wire it to the software
    agent whose handler runs on each tick; the handler's own ``SwSemantics`` timing then
    applies to what it sends."""
    p = exact_rational(period, "timer.period", SpecError)
    j = exact_rational(jitter, "timer.jitter", SpecError)
    u = exact_rational(until, "timer.until", SpecError)
    s = p if start is None else exact_rational(start, "timer.start", SpecError)
    if p <= 0:
        raise SpecError(f"timer.period must be > 0, got {p}", field="timer.period",
                        allowed="rational > 0 (seconds)")
    if not 0 <= 2 * j < p:
        raise SpecError(f"timer.jitter {j} with period {p}", field="timer.jitter",
                        allowed=f"0 <= jitter < {p / 2} s (ticks stay in order)")
    if s - j <= 0:
        raise SpecError(f"timer.start {s} with jitter {j} allows a tick at time <= 0",
                        field="timer.start", allowed=f"> {j} s")
    sends = []
    i = 0
    while s + i * p <= u:
        t = s + i * p
        sends.append(ExternalSend(QInterval(t - j, t + j), mk_imm_mesg(topic, Q(i))))
        i += 1
    if not sends:
        raise SpecError(f"timer.until {u} is before the first tick {s}", field="timer.until",
                        allowed=f">= {s} s")
    return ExternalAgent(tuple(sends))
