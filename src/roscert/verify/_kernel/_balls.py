"""KERNEL — exact/ball conversions and tight range enclosures of sin and cos.

Review notes
------------
* ``arb(fmpq(p, q))`` is rounded to ``ctx.prec`` but the ball *contains* ``p/q``; every function
  here keeps that containment. ``lower_q``/``upper_q`` turn a ball into exact rationals below/above
  every point of it (a ball's ``lower()``/``upper()`` are exact dyadics).
* :func:`trig_range` bounds ``cos`` and ``sin`` over an interval: the values at the (ball) end
  points, plus ±1 wherever a critical angle ``k·π/2`` *may* lie inside. "May" is decided with the
  integer range ``ceil(u.lower) … floor(w.upper)`` of the scaled end points, so an undecidable
  comparison only ever widens the result (sound), never narrows it.
* :func:`rational` admits only exact inputs (``int``/``Fraction``, never a float or a bool) into
  a proof; :func:`rational_bounds` gives the exact ends of a ball or of an exact point.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from flint import arb, fmpq

from roscert._checks import exact_rational
from roscert.errors import SpecError

__all__ = ["ball", "exact_q", "floor_upper", "lower_q", "rational", "rational_bounds", "upper_q",
           "trig_range"]


def ball(q: Fraction | int) -> arb:
    """An arb ball containing the rational ``q`` (exact when ``q`` is dyadic and fits)."""
    q = Fraction(q)
    return arb(fmpq(q.numerator, q.denominator))


def exact_q(x: arb) -> Fraction:
    """The rational value of an *exact* arb (``rad = 0``), e.g. a ball's ``lower()``."""
    m, e = x.mid().man_exp()
    mi, ei = int(m), int(e)
    return Fraction(mi << ei) if ei >= 0 else Fraction(mi, 1 << -ei)


def lower_q(x: arb) -> Fraction:
    """An exact rational ≤ every point of the ball ``x``."""
    if not x.is_finite():
        raise ArithmeticError(f"non-finite ball {x}")
    return exact_q(x.lower())


def upper_q(x: arb) -> Fraction:
    """An exact rational ≥ every point of the ball ``x``."""
    if not x.is_finite():
        raise ArithmeticError(f"non-finite ball {x}")
    return exact_q(x.upper())


def rational(value: Any, name: str) -> Fraction:
    """``value`` as a Fraction if it is an ``int`` or a ``Fraction``; otherwise a
    :class:`~roscert.errors.SpecError` naming the field ``name``."""
    return exact_rational(value, name, SpecError)


def rational_bounds(value: Any, name: str) -> tuple[Fraction, Fraction]:
    """Exact rationals ``(lo, hi)`` with ``lo ≤ value ≤ hi``: the ends of an arb ball, or
    ``(q, q)`` for an exact rational ``q`` (else a SpecError naming ``name``)."""
    if isinstance(value, arb):
        return lower_q(value), upper_q(value)
    q = rational(value, name)
    return q, q


def _int_of(x: arb) -> int:
    z = x.unique_fmpz()
    if z is None:
        raise ArithmeticError(f"{x} is not a single integer")
    return int(z)


def floor_upper(x: arb) -> int:
    """``⌊x.upper⌋``: an integer ≥ ⌊v⌋ for every ``v`` in the ball."""
    return _int_of(x.upper().floor())


def _ceil_int(x: arb) -> int:
    return _int_of(x.lower().ceil())


def _floor_int(x: arb) -> int:
    return floor_upper(x)


def trig_range(a: arb, b: arb, sa: arb, ca: arb, sb: arb, cb: arb, shift: arb,
               half_pi: arb) -> tuple[arb, arb, arb, arb]:
    """Enclose ``cos(θ − shift)`` and ``sin(θ − shift)`` over every ``θ ∈ [a, b]``.

    ``a``, ``b`` are balls containing the interval's end points (the interval is taken as
    ``[a.lower, b.upper]``); ``sa, ca`` (``sb, cb``) are balls containing ``sin``/``cos`` of
    ``a − shift`` (``b − shift``); ``half_pi`` contains π/2. Returns exact arbs
    ``(cos_lo, cos_hi, sin_lo, sin_hi)``.
    """
    cos_lo = arb.min(ca, cb).lower()
    cos_hi = arb.max(ca, cb).upper()
    sin_lo = arb.min(sa, sb).lower()
    sin_hi = arb.max(sa, sb).upper()
    k0 = _ceil_int((a.lower() - shift) / half_pi)
    k1 = _floor_int((b.upper() - shift) / half_pi)
    if k1 >= k0:
        kinds = {k % 4 for k in range(k0, min(k1, k0 + 3) + 1)}
        one = arb(1)
        if 0 in kinds:
            cos_hi = one
        if 1 in kinds:
            sin_hi = one
        if 2 in kinds:
            cos_lo = -one
        if 3 in kinds:
            sin_lo = -one
    return cos_lo, cos_hi, sin_lo, sin_hi
