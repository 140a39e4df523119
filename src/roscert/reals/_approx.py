"""Rational approximations and ε-decisions (ROSCoq ``approximate``, ``R2ZApprox``,
``simpleApproximate`` = ``tapprox``, ``approxDecLtRQ``), spec §2.4 and §4.4."""

from __future__ import annotations

from fractions import Fraction
from typing import Any, overload

from flint import arb, fmpq

from roscert.errors import BranchUndecided, InputError
from roscert.reals._real import (
    Arb,
    Operand,
    Real,
    _grid_point,
    _limit,
    _target_bits,
    coerce,
    grid_approx,
)

__all__ = [
    "approx",
    "arb_to_fraction",
    "lt_eps",
    "q2z_approx",
    "r2z_approx",
    "simple_approximate_err",
    "tapprox",
    "tapprox_ball",
]


def approx(x: Operand, eps: int | Fraction) -> Fraction:
    """A rational ``q`` with ``|x − q| ≤ eps`` (CoRN ``approximate``; ``eps`` a positive
    rational).  Exact values are returned unchanged; see :meth:`Real.approx`."""
    if type(x) is Real:
        return x.approx(eps)
    return coerce(x, "x").approx(eps)


def arb_to_fraction(v: Arb) -> Fraction:
    """The exact rational value of an exact arb (a midpoint or an endpoint)."""
    m, ex = v.mid().man_exp()
    mi, ei = int(m), int(ex)
    return Fraction(mi << ei) if ei >= 0 else Fraction(mi, 1 << -ei)


def lt_eps(a: Operand, b: Operand, eps: int | Fraction) -> bool:
    """ε-approximate decision of ``a < b`` (CoRN ``approxDecLtRQ`` / ``CR_epsilon_sign_dec``
    style); always terminates on evaluable arguments.

    * ``True``  guarantees ``a < b`` (strictly);
    * ``False`` guarantees ``a ≥ b − eps`` (``b`` exceeds ``a`` by at most ``eps``).

    Both can hold when ``b − eps ≤ a < b``; then either answer may be returned.  On two exact
    rationals the answer is exact (``a < b``).  ``eps`` is a positive rational.
    """
    x, y = coerce(a, "a"), coerce(b, "b")
    e = _check_eps(eps)
    t = _target_bits(e / 4)  # a ball of radius ≤ 2^-t ≤ eps/4
    if x.is_exact and y.is_exact:
        return bool(x.exact_value < y.exact_value)  # type: ignore[operator]
    d = y - x
    # radius ≤ eps/4 decides: lower > 0 gives True; otherwise mid ≤ rad, so upper ≤ 2·rad ≤ eps.
    ball = d._enclose(t)
    if ball > 0:
        return True
    upper = arb_to_fraction(ball.upper())
    assert upper <= e, "a ball of radius ≤ eps/4 not above 0 lies below eps"
    return False


def q2z_approx(q: int | Fraction) -> int:
    """ROSCoq ``Q2Zapprox``: the nearest integer to ``q``, halves rounded down
    (``⌊q⌋`` if ``q − ⌊q⌋ ≤ 1/2`` else ``⌊q⌋ + 1``); error ≤ 1/2."""
    if isinstance(q, bool) or not isinstance(q, (int, Fraction)):
        raise InputError(f"q2z_approx needs a rational, got {type(q).__name__}", field="q",
                         allowed="int or Fraction")
    num, den = q.numerator, q.denominator
    fl = num // den
    return fl if 2 * (num - fl * den) <= den else fl + 1  # q − ⌊q⌋ ≤ 1/2, in integers


def r2z_approx(r: Operand, eps: int | Fraction) -> int:
    """ROSCoq ``R2ZApprox r ε = Q2Zapprox(approximate(r, ε))``: an integer within
    ``ε + 1/2`` of ``r`` (``approximate`` is :func:`approx`; the same rational, rounded in
    integers without building the Fraction)."""
    x = coerce(r, "r")
    t = _target_bits(eps)
    q = x.exact_value
    if q is not None:
        return q2z_approx(q)
    num, k = grid_approx(x, t)
    return _q2z_dyadic(num, k)


def _q2z_dyadic(num: int, k: int) -> int:
    """``Q2Zapprox(num / 2^k)`` in integers."""
    if k <= 0:
        return num << -k
    fl = num >> k  # floor of num/2^k
    return fl if 2 * (num - (fl << k)) <= 1 << k else fl + 1  # halves round down


def _check_den(den: object) -> int:
    if type(den) is int and den > 0:
        return den
    if isinstance(den, bool) or not isinstance(den, int) or den <= 0:
        raise InputError(f"den must be a positive integer, got {den!r}", field="den",
                         allowed="integer ≥ 1")
    return den


def _check_eps(eps: object) -> Fraction:
    if type(eps) is Fraction and eps.numerator > 0:  # the hot path: no abc checks
        return eps
    if isinstance(eps, bool) or not isinstance(eps, (int, Fraction)) or eps <= 0:
        raise InputError(f"eps must be a positive rational, got {eps!r}", field="eps",
                         allowed="positive int or Fraction")
    return Fraction(eps)


def simple_approximate_err(den: int, eps: int | Fraction) -> Fraction:
    """ROSCoq ``simpleApproximateErr den ε = (ε + 1/2)/den``: the bound on
    ``|r − tapprox(r, den, ε)|`` (lemma ``simpleApproximateSpec``)."""
    return (_check_eps(eps) + Fraction(1, 2)) / _check_den(den)


def tapprox_ball(r: Arb, den: int, eps: int | Fraction) -> Arb:
    """A ball containing every possible ``tapprox(x, den, eps)`` for every ``x`` in the ball
    ``r``: ``Q2Zapprox`` is monotone, so the results lie between
    ``Q2Zapprox(lo·den − eps)/den`` and ``Q2Zapprox(hi·den + eps)/den``.  Raises
    ``BranchUndecided`` for a non-finite ball."""
    den = _check_den(den)
    e = _check_eps(eps)
    if not r.is_finite():
        raise BranchUndecided("tapprox: the ball is not finite", field="r",
                              allowed="a finite ball")
    scaled = r * den  # outward rounded
    lo = q2z_approx(arb_to_fraction(scaled.lower()) - e)
    hi = q2z_approx(arb_to_fraction(scaled.upper()) + e)
    return arb(fmpq(lo, den)).union(arb(fmpq(hi, den)))


#: (eps, den, t, 2^-(t+1)) of the last tapprox call; one tuple, consistent across threads
_last_grid: tuple[object, int, int, Arb] = (None, 0, 0, None)


@overload
def tapprox(r: Real | int | Fraction, den: int, eps: int | Fraction) -> Fraction: ...


@overload
def tapprox(r: Arb, den: int, eps: int | Fraction) -> Any: ...


def tapprox(r: Any, den: int, eps: int | Fraction) -> Any:
    """ROSCoq ``simpleApproximate`` (written ``tapprox``): ``R2ZApprox(r·den, ε)/den``, a
    rational with denominator ``den`` (``delRes``) within ``(ε + 1/2)/den`` of ``r``
    (:func:`simple_approximate_err`).  Spec §2.4: with ``den = 1000``, ``ε = 1/10000``,
    ``tapprox(π/4 / (1/2)) = 1571/1000``.

    On an arb ball (region certificates) it returns, at the current ``ctx.prec``, a ball that
    contains every possible result (:func:`tapprox_ball`)."""
    if type(r) is Real and r._q is None and type(den) is int and den > 0:
        # the hot path (a program's duration): the enclosure made when r was built usually
        # suffices (grid_approx's first test, without its calls); a program passes the same
        # eps object every time, so t and the radius bound are looked up by identity
        global _last_grid
        last_eps, last_den, t, lim = _last_grid
        if eps is not last_eps or den != last_den:
            t = _target_bits(eps) + den.bit_length()  # checks eps
            lim = _limit(t + 1)
            _last_grid = (eps, den, t, lim)
        b = r._ball
        if b.is_finite() and b.rad() <= lim:
            num, k = _grid_point(b, t)
        else:
            num, k = grid_approx(r, t)
        return Fraction(_q2z_dyadic(num * den, k), den)
    den = _check_den(den)
    e = _check_eps(eps)
    if isinstance(r, arb):
        return tapprox_ball(r, den, e)
    x = coerce(r, "r")
    q = x.exact_value
    if q is not None:
        return Fraction(q2z_approx(q * den), den)
    # approximate(r·den, ε) as den·(num/2^k) with |r − num/2^k| ≤ 2^-(t+s) and den ≤ 2^s, so
    # the error is ≤ 2^-t ≤ ε: no r·den node, the scaling is exact integer arithmetic
    s = den.bit_length()
    num, k = grid_approx(x, _target_bits(e) + s)
    return Fraction(_q2z_dyadic(num * den, k), den)
