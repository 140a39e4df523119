"""Plants: how the simulator resolves every choice a spec leaves open.

A CPS's specs allow a *set* of behaviours: delivery delays anywhere in ``accDelDelay``, send times
within ``timingAcc`` of the ideal, external sends anywhere in their windows, and velocity signals
anywhere inside each command's ``changesTo`` envelope. A :class:`Plant` picks one member:

* ``nominal`` — the centre: midpoint delays, zero jitter, linear ramps to the exact target over
  the whole reaction time;
* ``random`` — uniform within spec, exact rationals with a bounded denominator, seeded;
* ``adversarial`` — extremes only (bang-bang velocities at ``v ± ε``, the transition as early or
  as late as ``reacTime`` allows, delays and jitter at their bounds), pushed in the direction an
  :class:`Objective` names; choices it does not name are random corners (seeded), so repeated
  runs sample the corners of the envelope, and :func:`roscert.sim.search_extreme` climbs them.

Every plant returns signals continuous in time (``TContR``): an "instant" switch is a ramp of
duration ``reacTime / jump_resolution``.
"""

from __future__ import annotations

import random
from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Protocol

from roscert.agents import EnvelopePhase
from roscert.errors import InputError, SpecError
from roscert.loe import in_interval
from roscert.physics import PiecewisePolynomial

Q = Fraction
DecisionKey = tuple[Hashable, ...]


class Plant(Protocol):
    """Resolves the choices a spec leaves open. ``kind`` is ``"delivery"``, ``"jitter"``,
    ``"external"`` or ``"emission"`` (a sensor's send time in its window); ``key`` identifies
    the decision uniquely within a run (for replay). A plant may declare ``time_grid`` (an int):
    its times are multiples of ``1/(time_grid·den)`` for ``den`` the interval ends'
    denominators, which lets the simulator fix its time base once."""

    name: str

    def choose_time(self, kind: str, key: DecisionKey, lo: Fraction, hi: Fraction,
                    lo_open: bool = False, hi_open: bool = False) -> Fraction:
        """A rational in the interval (seconds)."""
        ...

    def actuate(self, key: DecisionKey, signal: str, phase: EnvelopePhase, before: Fraction
                ) -> PiecewisePolynomial:
        """A continuous signal (absolute time) that from ``tm = phase.start`` on satisfies
        ``changesTo(f, tm, t, phase.target, phase.reaction_time, phase.eps)`` for every ``t`` and
        has ``f(tm) = before``. Its values before ``tm`` are irrelevant."""
        ...


def _at(lo: Fraction, hi: Fraction, num: int, den: int) -> Fraction:
    """``lo + (hi − lo)·num/den`` exactly, normalised once (the plants' hot path: no
    intermediate Fractions)."""
    a, b = lo.numerator, lo.denominator
    c, d = hi.numerator, hi.denominator
    ad = a * d
    return Fraction(ad * den + (c * b - ad) * num, b * d * den)


def _ramp(points: list[tuple[Fraction, Fraction]]) -> PiecewisePolynomial:
    dedup: list[tuple[Fraction, Fraction]] = []
    for t, v in points:
        if dedup and t == dedup[-1][0]:
            if v != dedup[-1][1]:
                raise SpecError(f"a velocity cannot jump at t = {t} from {dedup[-1][1]} to {v}",
                                field="reac_time", allowed="> 0 when a command changes the value")
            continue
        dedup.append((t, v))
    return PiecewisePolynomial.piecewise_linear(dedup)


def _check_reachable(phase: EnvelopePhase, before: Fraction) -> None:
    if phase.reaction_time == 0 and abs(before - phase.target) > phase.eps:
        raise SpecError(f"a command to {phase.target} (eps {phase.eps}) with reacTime 0 needs a "
                        f"jump from {before}; continuous signals cannot realise it",
                        field="reac_time", allowed="> 0 (seconds)")


@dataclass
class NominalPlant:
    """The centre of every spec: midpoint delays and windows, zero send jitter, and a linear ramp
    from the current value to the exact target over the whole reaction time."""

    name: str = "nominal"

    @property
    def time_grid(self) -> int:
        """Chosen times are on the grid ``1/(2·den)`` of the interval ends (midpoints)."""
        return 2

    def choose_time(self, kind: str, key: DecisionKey, lo: Fraction, hi: Fraction,
                    lo_open: bool = False, hi_open: bool = False) -> Fraction:
        if kind == "jitter":
            return Q(0) if lo <= 0 <= hi else (lo if lo > 0 else hi)
        return _at(lo, hi, 1, 2)

    def actuate(self, key: DecisionKey, signal: str, phase: EnvelopePhase, before: Fraction
                ) -> PiecewisePolynomial:
        _check_reachable(phase, before)
        tm = phase.start.lo
        if phase.reaction_time == 0:
            return _ramp([(tm, before)]) if before == phase.target else _ramp(
                [(tm, before), (tm + Q(1, 10**6), phase.target)])
        return _ramp([(tm, before), (tm + phase.reaction_time, phase.target)])


@dataclass
class RandomPlant:
    """Uniform choices within spec, reproducible from ``seed``: times on a grid of
    ``resolution`` steps per interval; a random transition time ``tr ∈ (tm, tm + R]``, a random
    level within ``ε`` of the target reached at ``tr`` (through an optional random intermediate
    value inside the transition bounds), then up to ``wiggles`` random knots inside the ``ε``
    band before settling."""

    seed: int | None = None
    resolution: int = 1000
    wiggles: int = 2
    name: str = "random"
    rng: random.Random = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.resolution < 2:
            raise InputError(f"resolution must be >= 2, got {self.resolution}",
                             field="resolution", allowed="integer >= 2")
        self.rng = random.Random(self.seed)

    @property
    def time_grid(self) -> int:
        """Chosen times are on the grid ``1/(resolution²·den)`` of the interval ends."""
        return self.resolution * self.resolution

    def _uniform(self, lo: Fraction, hi: Fraction) -> Fraction:
        return _at(lo, hi, self.rng.randint(0, self.resolution), self.resolution)

    def choose_time(self, kind: str, key: DecisionKey, lo: Fraction, hi: Fraction,
                    lo_open: bool = False, hi_open: bool = False) -> Fraction:
        # uniform on res + 1 grid points of [lo + o₁·w/res, hi − o₂·w/res] (an open end is kept one
        # step off): lo + w·(o₁·res + (res − o₁ − o₂)·k)/res²
        res = self.resolution
        k = self.rng.randint(0, res)
        o1, o2 = int(lo_open), int(hi_open)
        if not (o1 or o2):
            return _at(lo, hi, k, res)
        return _at(lo, hi, o1 * res + (res - o1 - o2) * k, res * res)

    def actuate(self, key: DecisionKey, signal: str, phase: EnvelopePhase, before: Fraction
                ) -> PiecewisePolynomial:
        _check_reachable(phase, before)
        tm, r, v, e = phase.start.lo, phase.reaction_time, phase.target, phase.eps
        band_lo, band_hi = v - e, v + e
        b_lo, b_hi = min(before, band_lo), max(before, band_hi)
        if r == 0:
            r = Q(1, 10**6)  # before is already in the band: any path inside the band will do
            b_lo, b_hi = band_lo, band_hi
        tr = tm + r * Q(self.rng.randint(1, self.resolution), self.resolution)
        pts = [(tm, before)]
        if self.rng.random() < 0.5 and tr - tm > 0:
            pts.append(((tm + tr) / 2, self._uniform(b_lo, b_hi)))
        pts.append((tr, self._uniform(band_lo, band_hi)))
        t = tr
        for _ in range(self.rng.randint(0, self.wiggles)):
            t = t + r * Q(self.rng.randint(1, self.resolution), self.resolution) + Q(1, 100)
            pts.append((t, self._uniform(band_lo, band_hi)))
        return _ramp(pts)


@dataclass(frozen=True)
class Objective:
    """Which extreme an adversarial plant picks.

    * ``signals`` — model signal name (e.g. ``"lin_vel"``, ``"omega"``) → ``+1`` (push the signal
      up: bang-bang at ``v + ε``) or ``−1`` (down, ``v − ε``);
    * ``timing`` — ``+1`` late (delays at their upper bounds, jitter ``+timingAcc``, sensor
      sends at the end of their windows), ``−1`` early, ``0`` random corners (sensor sends then
      still default to late);
    * ``overrides`` — per-decision signs (decision keys as a plant records them), which the
      search uses to flip single choices.

    Signals not named get random signs (seeded): a random corner of the envelope.
    """

    signals: Mapping[str, int] = field(default_factory=dict)
    timing: int = 0
    overrides: Mapping[DecisionKey, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, d in list(self.signals.items()) + [("timing", self.timing)]:
            if d not in (-1, 0, 1):
                raise InputError(f"direction for {name!r} is {d}", field=f"objective.{name}",
                                 allowed="-1, 0 or +1")


@dataclass
class AdversarialPlant:
    """Extremes only: every time at a bound of its interval, every velocity bang-bang at an edge
    of its ``ε`` band, the transition as early as possible when heading for the chosen edge
    (a ramp of ``reacTime/jump_resolution``) or as late as ``reacTime`` allows when the current
    value is already beyond it. Directions come from ``objective``; the sign of every decision
    actually taken is recorded in ``decisions`` (key → ±1) for replay and search."""

    objective: Objective = field(default_factory=Objective)
    seed: int | None = None
    resolution: int = 1000
    jump_resolution: int = 1000
    name: str = "adversarial"
    decisions: dict[DecisionKey, int] = field(default_factory=dict)
    rng: random.Random = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.resolution < 2 or self.jump_resolution < 1:
            raise InputError("resolution must be >= 2 and jump_resolution >= 1",
                             field="resolution", allowed="resolution >= 2, jump_resolution >= 1")
        self.rng = random.Random(self.seed)

    @property
    def time_grid(self) -> int:
        """Chosen times are interval ends or one ``1/resolution`` step inside an open end."""
        return self.resolution

    def _sign(self, key: DecisionKey, preferred: int) -> int:
        d = self.objective.overrides.get(key, preferred) if self.objective.overrides else \
            preferred
        if d == 0:
            d = self.rng.choice((-1, 1))
        self.decisions[key] = d
        return d

    def choose_time(self, kind: str, key: DecisionKey, lo: Fraction, hi: Fraction,
                    lo_open: bool = False, hi_open: bool = False) -> Fraction:
        res = self.resolution
        # a sensor alerting as late as its spec allows is the adversary's default (design
        # §3a: late alerts push the plant towards what they guard against)
        pref = self.objective.timing or (1 if kind == "emission" else 0)
        if self._sign((kind, *key), pref) > 0:
            return _at(lo, hi, res - 1, res) if hi_open else hi
        return _at(lo, hi, 1, res) if lo_open else lo

    def actuate(self, key: DecisionKey, signal: str, phase: EnvelopePhase, before: Fraction
                ) -> PiecewisePolynomial:
        _check_reachable(phase, before)
        tm, r, v, e = phase.start.lo, phase.reaction_time, phase.target, phase.eps
        d = self._sign(("signal", *key), self.objective.signals.get(signal, 0))
        edge = v + e if d > 0 else v - e
        jump = r / self.jump_resolution if r > 0 else Q(1, 10**6)
        beyond = before > edge if d > 0 else before < edge
        if beyond and r > 0:
            # Already past the chosen edge: stay there as long as reacTime allows, then return.
            return _ramp([(tm, before), (tm + r - jump, before), (tm + r, edge)])
        return _ramp([(tm, before), (tm + jump, edge)])


@dataclass(frozen=True)
class Choice:
    """One time a plant chose: ``kind`` and ``key`` (as :meth:`Plant.choose_time` got them),
    the ``value`` (seconds) and the admissible interval it was chosen from."""

    kind: str
    key: DecisionKey
    value: Fraction
    lo: Fraction
    hi: Fraction
    lo_open: bool
    hi_open: bool

    def admits(self, t: Fraction) -> bool:
        return in_interval(t, self.lo, self.hi, self.lo_open, self.hi_open)


@dataclass
class SchedulePlant:
    """Replays a **schedule** (``(kind, key) → time``) over a ``base`` plant and records every
    choice it makes (``record``, in order).

    A scheduled time is used when it is admissible in the interval the simulator offers now
    (earlier changes may have moved it, e.g. a sensor's window); otherwise, and for every
    unscheduled decision and all signals, the base plant decides. With a deterministic base
    (``nominal``) a schedule reproduces its run exactly, which is what :func:`roscert.sim.shrink`
    needs: deleting an entry reverts that choice to the base plant's."""

    base: Plant = field(default_factory=NominalPlant)
    schedule: Mapping[tuple[str, DecisionKey], Fraction] = field(default_factory=dict)
    record: dict[tuple[str, DecisionKey], Choice] = field(default_factory=dict)
    name: str = field(init=False, default="schedule")

    def __post_init__(self) -> None:
        self.name = f"schedule({self.base.name})"

    @property
    def time_grid(self) -> int:
        return int(getattr(self.base, "time_grid", 1))

    def choose_time(self, kind: str, key: DecisionKey, lo: Fraction, hi: Fraction,
                    lo_open: bool = False, hi_open: bool = False) -> Fraction:
        t = self.schedule.get((kind, key))
        c = Choice(kind, key, Q(0), lo, hi, lo_open, hi_open)
        if t is None or not c.admits(t):
            t = self.base.choose_time(kind, key, lo, hi, lo_open, hi_open)
        self.record[(kind, key)] = Choice(kind, key, t, lo, hi, lo_open, hi_open)
        return t

    def actuate(self, key: DecisionKey, signal: str, phase: EnvelopePhase, before: Fraction
                ) -> PiecewisePolynomial:
        return self.base.actuate(key, signal, phase, before)


PLANTS: dict[str, type[NominalPlant] | type[RandomPlant] | type[AdversarialPlant]] = {
    "nominal": NominalPlant,
    "random": RandomPlant,
    "adversarial": AdversarialPlant,
}
"""Plant registry: name → class (``PLANTS["random"](seed=3)``)."""


def make_plant(name: str, **options: object) -> Plant:
    """Instantiate a registered plant by name with its options (e.g. ``seed=...``)."""
    try:
        cls = PLANTS[name]
    except KeyError:
        raise InputError(f"unknown plant {name!r}", field="plant",
                         allowed=", ".join(PLANTS)) from None
    if name == "nominal":
        options.pop("seed", None)
    return cls(**options)  # type: ignore[arg-type]
