"""TRUSTED (``docs/trusted-base.md``) — the property rules a user's system can be **proved**
against, and the map from a system's schedules to the kernel's rules (issue 11).

Review notes
------------
* :func:`prove_property` is the only place a user system's kernel proof is made: one swept tube
  per robot from that robot's own schedule (``cps_schedules`` keys them by location), then the
  kernel rule of the property with the robot's own placement and radius. A wrong robot, tube,
  placement or radius here would prove the wrong statement.
* The rule classes are final (``_Rule.__init_subclass__``) and are recognised by exact type
  (:func:`is_kernel_rule`), so a subclass cannot change how a rule is evaluated; their
  ``describe`` is the certificate's statement of what the kernel proved.
* ``margin_at`` (a concrete run) and ``Robot.world_enclose`` serve the witness and the
  falsifier only; a bug there cannot make a proof.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Protocol

from flint import arb, fmpq

from roscert._checks import exact_rational
from roscert.cps import Execution
from roscert.errors import SpecError
from roscert.loe import Loc
from roscert.physics import PiecewisePolynomial
from roscert.verify import (
    Placement,
    Proved,
    SweptTube,
    UnicycleSchedule,
    prove_all,
    prove_coordinate_bound,
    prove_keep_apart,
    prove_reach,
    prove_sweep,
    prove_within_radius,
    q_str,
)

Q = Fraction

__all__ = ["AllOf", "KeepApart", "Property", "PropertyProof", "RestsWithin", "Robot",
           "StaysAbove", "StaysBelow", "is_kernel_rule", "prove_property"]


def _ball(q: Fraction) -> arb:
    return arb(fmpq(q.numerator, q.denominator))


def _lo(x: arb) -> Fraction:
    m, e = x.lower().mid().man_exp()
    return Fraction(int(m) << int(e)) if int(e) >= 0 else Fraction(int(m), 1 << -int(e))


def _hi(x: arb) -> Fraction:
    m, e = x.upper().mid().man_exp()
    return Fraction(int(m) << int(e)) if int(e) >= 0 else Fraction(int(m), 1 << -int(e))


@dataclass(frozen=True)
class Robot:
    """A robot of the CPS as the certifier sees it.

    * ``loc`` — its actuator location: a :class:`~roscert.cps.DeviceAgent` whose spec is a
      :class:`~roscert.physics.VelocityActuator` with one signal (a robot on a line, ``x' = v``)
      or two (``linear``, ``angular``: a unicycle, ROSCoq's ``HwAgent``);
    * ``position`` — how to read its position from a run's physics (robot frame, metres): a
      planar path (``enclose(t) -> (x, y)`` balls, e.g. ``ICreate.position``) or, on a line, a
      :class:`~roscert.physics.PiecewisePolynomial` ``x(t)``;
    * ``placement`` — its frame in the world (:class:`~roscert.verify.Placement`);
    * ``radius`` — its body's radius (metres, ≥ 0)."""

    loc: Loc
    position: Callable[[Any], Any]
    placement: Placement = field(default_factory=Placement)
    radius: Fraction = Q(0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius",
                           exact_rational(self.radius, f"robot {self.loc}.radius", SpecError))
        if self.radius < 0:
            raise SpecError(f"robot {self.loc!r} radius {self.radius} < 0",
                            field=f"robot {self.loc}.radius", allowed="metres >= 0")

    def world_enclose(self, physics: Any, t: Fraction) -> tuple[arb, arb]:
        """Balls containing the world position at time ``t`` (seconds) of a run."""
        path = self.position(physics)
        if isinstance(path, PiecewisePolynomial):
            x, y = path.enclose(t), arb(0)
        else:
            x, y = path.enclose(t)
        p = self.placement
        c, s = _ball(p.cos), _ball(p.sin)
        return _ball(p.x) + c * x - s * y, _ball(p.y) + s * x + c * y

    def world_float(self, physics: Any, ts: Sequence[float]) -> tuple[list[float], list[float]]:
        """Float world positions at ``ts`` (for pictures only)."""
        path = self.position(physics)
        if isinstance(path, PiecewisePolynomial):
            xs, ys = list(path.at_float(ts)), [0.0] * len(ts)
        else:
            xs, ys = (list(v) for v in path.at_float(ts))
        p = self.placement
        c, s = float(p.cos), float(p.sin)
        return ([float(p.x) + c * x - s * y for x, y in zip(xs, ys, strict=True)],
                [float(p.y) + s * x + c * y for x, y in zip(xs, ys, strict=True)])


@dataclass(frozen=True)
class PropertyProof:
    """What a kernel property rule found from the proved tubes: ``margin`` (a proved lower bound,
    metres; ``≥ 0`` iff proved), ``numbers`` for the report, ``basis`` the kernel result the
    margin rests on (a tube or a separation) and ``proof`` the kernel's result for the **whole**
    property (``None``: not implied). Only the pipeline makes one, from a kernel rule."""

    margin: Fraction
    numbers: Mapping[str, str]
    basis: Proved[Any]
    proof: Proved[Any] | None

    @property
    def holds(self) -> bool:
        return self.proof is not None


class Property(Protocol):
    """What a certifiable system must satisfy at **every** time: ``robots`` it talks about,
    ``describe``, and ``margin_at`` — an exact interval containing the margin (metres; negative =
    violated) on a concrete run at time ``t``. The kernel's rules (:class:`StaysBelow`,
    :class:`StaysAbove`, :class:`KeepApart`, :class:`RestsWithin`, :class:`AllOf` of them) can
    be **proved**; any other class with these methods is only falsified (label **tested** or
    **refuted**)."""

    @property
    def name(self) -> str: ...

    @property
    def robots(self) -> tuple[Loc, ...]: ...

    def describe(self) -> str: ...

    def margin_at(self, execution: Execution, robots: Mapping[Loc, Robot], t: Fraction
                  ) -> tuple[Fraction, Fraction]: ...


class _Rule:
    """A kernel property rule: final (a subclass could override how it is evaluated)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        if cls.__module__ != __name__:
            raise TypeError(f"{cls.__name__}: the kernel's property rules cannot be subclassed; "
                            f"write your own property class (it can be tested or refuted)")
        super().__init_subclass__(**kwargs)


@dataclass(frozen=True)
class _CoordinateRule(_Rule):
    robot: Loc
    bound: Fraction
    axis: str = "x"

    def __post_init__(self) -> None:
        object.__setattr__(self, "bound", exact_rational(self.bound, "property.bound", SpecError))
        if self.axis not in ("x", "y"):
            raise SpecError(f"property axis {self.axis!r}", field="property.axis",
                            allowed="'x' or 'y'")

    _below = True

    @property
    def name(self) -> str:
        return type(self).__name__

    @property
    def robots(self) -> tuple[Loc, ...]:
        return (self.robot,)

    def describe(self) -> str:
        rel = "+ radius <=" if self._below else "- radius >="
        return f"{self.robot}: {self.axis} {rel} {q_str(self.bound)} m at every time"

    def margin_at(self, execution: Execution, robots: Mapping[Loc, Robot], t: Fraction
                  ) -> tuple[Fraction, Fraction]:
        r = robots[self.robot]
        x, y = r.world_enclose(execution.physics, t)
        c = x if self.axis == "x" else y
        if self._below:
            return self.bound - r.radius - _hi(c), self.bound - r.radius - _lo(c)
        return _lo(c) - r.radius - self.bound, _hi(c) - r.radius - self.bound


@dataclass(frozen=True)
class StaysBelow(_CoordinateRule):
    """The robot's body never passes ``bound`` (metres) along the world ``axis`` (``"x"`` or
    ``"y"``): ``centre + radius ≤ bound`` at every time (e.g. a wall). A kernel rule."""


@dataclass(frozen=True)
class StaysAbove(_CoordinateRule):
    """The robot's body stays above ``bound`` (metres) along the world ``axis``:
    ``centre − radius ≥ bound`` at every time. A kernel rule."""

    _below = False


@dataclass(frozen=True)
class KeepApart(_Rule):
    """Two robots' bodies never come closer than ``clearance`` (metres): the distance of their
    centres is at least ``radius_a + radius_b + clearance`` at every time. A kernel rule."""

    a: Loc
    b: Loc
    clearance: Fraction

    def __post_init__(self) -> None:
        object.__setattr__(self, "clearance",
                           exact_rational(self.clearance, "property.clearance", SpecError))
        if self.a == self.b:
            raise SpecError("KeepApart needs two different robots", field="property.b",
                            allowed=f"a robot other than {self.a!r}")

    @property
    def name(self) -> str:
        return "KeepApart"

    @property
    def robots(self) -> tuple[Loc, ...]:
        return (self.a, self.b)

    def describe(self) -> str:
        return (f"{self.a} and {self.b}: bodies at least {q_str(self.clearance)} m apart at "
                f"every time")

    def required(self, robots: Mapping[Loc, Robot]) -> Fraction:
        """The least admissible centre distance, metres."""
        return robots[self.a].radius + robots[self.b].radius + self.clearance

    def margin_at(self, execution: Execution, robots: Mapping[Loc, Robot], t: Fraction
                  ) -> tuple[Fraction, Fraction]:
        ax, ay = robots[self.a].world_enclose(execution.physics, t)
        bx, by = robots[self.b].world_enclose(execution.physics, t)
        d = ((ax - bx) ** 2 + (ay - by) ** 2).sqrt()
        need = self.required(robots)
        return _lo(d) - need, _hi(d) - need


@dataclass(frozen=True)
class RestsWithin(_Rule):
    """From ``after`` seconds on, the robot's centre stays within ``radius`` metres of the world
    point ``(x, y)`` (with ``after`` at or past its last command's reaction: the pose at rest).
    A kernel rule."""

    robot: Loc
    x: Fraction
    y: Fraction
    radius: Fraction
    after: Fraction = Q(0)

    def __post_init__(self) -> None:
        for name in ("x", "y", "radius", "after"):
            object.__setattr__(self, name, exact_rational(getattr(self, name),
                                                          f"property.{name}", SpecError))
        if self.radius < 0 or self.after < 0:
            raise SpecError(f"radius {self.radius}, after {self.after}",
                            field="property.radius/after", allowed="metres >= 0, seconds >= 0")

    @property
    def name(self) -> str:
        return "RestsWithin"

    @property
    def robots(self) -> tuple[Loc, ...]:
        return (self.robot,)

    def describe(self) -> str:
        return (f"{self.robot}: within {q_str(self.radius)} m of ({q_str(self.x)}, "
                f"{q_str(self.y)}) at every time >= {q_str(self.after)} s")

    def margin_at(self, execution: Execution, robots: Mapping[Loc, Robot], t: Fraction
                  ) -> tuple[Fraction, Fraction]:
        if t < self.after:   # nothing is required before ``after``
            return self.radius, self.radius
        px, py = robots[self.robot].world_enclose(execution.physics, t)
        d = ((px - _ball(self.x)) ** 2 + (py - _ball(self.y)) ** 2).sqrt()
        return self.radius - _hi(d), self.radius - _lo(d)


@dataclass(frozen=True)
class AllOf(_Rule):
    """Every one of ``parts`` holds at every time (the margin is the least of theirs). A kernel
    rule when every part is one; otherwise only tested or refuted."""

    parts: tuple[Any, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "parts", tuple(self.parts))
        if not self.parts:
            raise SpecError("AllOf needs at least one property", field="property.parts",
                            allowed="one or more properties")

    @property
    def name(self) -> str:
        return "AllOf"

    @property
    def robots(self) -> tuple[Loc, ...]:
        return tuple(dict.fromkeys(loc for p in self.parts for loc in p.robots))

    def describe(self) -> str:
        return "all of: " + "; ".join(p.describe() for p in self.parts)

    def margin_at(self, execution: Execution, robots: Mapping[Loc, Robot], t: Fraction
                  ) -> tuple[Fraction, Fraction]:
        ms = [p.margin_at(execution, robots, t) for p in self.parts]
        return min(m[0] for m in ms), min(m[1] for m in ms)


def is_kernel_rule(prop: Any) -> bool:
    """Whether ``prop`` is one of the kernel's property rules (so it can be **proved**)."""
    if type(prop) is AllOf:
        return all(is_kernel_rule(p) for p in prop.parts)
    return type(prop) in (StaysBelow, StaysAbove, KeepApart, RestsWithin)


def _rule_proof(prop: Any, tubes: Mapping[Loc, Proved[SweptTube]], robots: Mapping[Loc, Robot]
                ) -> PropertyProof:
    """The kernel's rule for ``prop`` (:func:`is_kernel_rule` must hold)."""
    if type(prop) in (StaysBelow, StaysAbove):
        r = robots[prop.robot]
        below = type(prop) is StaysBelow
        proof, margin = prove_coordinate_bound(tubes[prop.robot], str(prop.robot), r.placement,
                                               r.radius, prop.axis, prop.bound, below=below)
        ex, ey = tubes[prop.robot].claim.extent(r.placement)
        iv = ex if prop.axis == "x" else ey
        key = f"{'sup' if below else 'inf'} {prop.axis}"
        return PropertyProof(margin, {key: q_str(iv.hi if below else iv.lo),
                                      "margin_m": q_str(margin)}, tubes[prop.robot], proof)
    if type(prop) is KeepApart:
        ra, rb = robots[prop.a], robots[prop.b]
        whole, sep = prove_keep_apart(str(prop.a), tubes[prop.a], ra.placement, ra.radius,
                                      str(prop.b), tubes[prop.b], rb.placement, rb.radius,
                                      prop.clearance)
        need = prop.required(robots)
        min_sq = sep.claim.min_sq
        d_lo = _lo(_ball(min_sq).sqrt())     # a rational ≤ the proved minimum distance
        ta, tb = sep.claim.closest
        return PropertyProof(d_lo - need,    # rounded down; the rule decides exactly
                             {"min_centre_distance_sq_m2": q_str(min_sq),
                              "min_centre_distance_m_at_least": q_str(d_lo),
                              "required_centre_distance_m": q_str(need),
                              "closest_times_s": f"{ta} / {tb}",
                              "piece_pairs": str(sep.claim.pairs)}, sep, whole)
    if type(prop) is RestsWithin:
        r = robots[prop.robot]
        within, far = prove_within_radius(tubes[prop.robot], str(prop.robot), r.placement,
                                          prop.x, prop.y, prop.radius, prop.after)
        d_hi = _hi(_ball(far).sqrt())   # a rational ≥ the proved farthest distance
        return PropertyProof(prop.radius - d_hi, {"max_distance_sq_m2": q_str(far),
                                                  "max_distance_m_at_most": q_str(d_hi),
                                                  "radius_m": q_str(prop.radius)},
                             tubes[prop.robot], within)
    assert type(prop) is AllOf
    parts = [_rule_proof(p, tubes, robots) for p in prop.parts]
    conj = prove_all([p.proof for p in parts if p.proof is not None]) \
        if all(p.holds for p in parts) else None
    numbers = {f"{i}.{k}": v for i, p in enumerate(parts) for k, v in p.numbers.items()}
    return PropertyProof(min(p.margin for p in parts), numbers, parts[0].basis, conj)


def prove_property(prop: Any, schedules: Mapping[Loc, UnicycleSchedule],
                   robots: Mapping[Loc, Robot], sample_step: Fraction) -> PropertyProof:
    """The kernel's proof of ``prop`` (:func:`is_kernel_rule` must hold): each robot's swept
    tube (:func:`~roscert.verify.prove_reach` with a time index every ``sample_step`` seconds,
    :func:`~roscert.verify.prove_sweep`), then the property's kernel rule."""
    if not is_kernel_rule(prop):
        raise SpecError(f"{type(prop).__name__} is not a kernel property rule",
                        field="property", allowed="StaysBelow, StaysAbove, KeepApart, RestsWithin, AllOf")
    tubes: dict[Loc, Proved[SweptTube]] = {}
    for loc, s in schedules.items():
        rest = s.commands[-1].receive.hi + s.reaction_time
        n = int(rest / sample_step)
        tubes[loc] = prove_sweep(prove_reach(s, samples=[sample_step * k
                                                         for k in range(1, n + 1)]))
    return _rule_proof(prop, tubes, robots)
