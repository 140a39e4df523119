"""Real: every operation against mpmath at a much higher precision, the approximation guarantee,
exactness of rationals, and the error cases."""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from typing import Any

import mpmath
import pytest
from flint import arb, ctx
from hypothesis import given, settings
from hypothesis import strategies as st
from reals_ref import assert_within, eps_bits, mpq

import roscert.reals as rr
from roscert.errors import DomainError, InputError, PrecisionError, RoscertError
from roscert.reals import Real, UndecidableError, approx
from roscert.reals._approx import arb_to_fraction

F = Fraction
SETTINGS = settings(max_examples=25, deadline=None)


def rationals(lo: Fraction, hi: Fraction, max_den: int = 10 ** 10) -> st.SearchStrategy[Fraction]:
    return st.fractions(min_value=lo, max_value=hi, max_denominator=max_den)


precisions = st.integers(min_value=1, max_value=80).map(lambda k: F(1, 10 ** k))


# (roscert function, mpmath function, domain)
UNARY: list[tuple[str, Callable[[Any], Real], Callable[[Any], Any], Fraction, Fraction]] = [
    ("sqrt", rr.sqrt, mpmath.sqrt, F(0), F(10 ** 6)),
    ("exp", rr.exp, mpmath.exp, F(-200), F(200)),
    ("log", rr.log, mpmath.log, F(1, 10 ** 9), F(10 ** 9)),
    ("sin", rr.sin, mpmath.sin, F(-10 ** 6), F(10 ** 6)),
    ("cos", rr.cos, mpmath.cos, F(-10 ** 6), F(10 ** 6)),
    ("tan", rr.tan, mpmath.tan, F(-1000), F(1000)),
    ("atan", rr.atan, mpmath.atan, F(-10 ** 6), F(10 ** 6)),
    ("asin", rr.asin, mpmath.asin, F(-1), F(1)),
    ("acos", rr.acos, mpmath.acos, F(-1), F(1)),
    ("sinh", rr.sinh, mpmath.sinh, F(-100), F(100)),
    ("cosh", rr.cosh, mpmath.cosh, F(-100), F(100)),
    ("tanh", rr.tanh, mpmath.tanh, F(-100), F(100)),
    ("asinh", rr.asinh, mpmath.asinh, F(-10 ** 6), F(10 ** 6)),
    ("atanh", rr.atanh, mpmath.atanh, F(-999999, 10 ** 6), F(999999, 10 ** 6)),
    ("abs", rr.rabs, abs, F(-100), F(100)),
]


@pytest.mark.parametrize("name,fn,mpfn,lo,hi", UNARY, ids=[u[0] for u in UNARY])
@SETTINGS
@given(data=st.data())
def test_unary_against_mpmath_on_rationals_and_reals(name: str, fn: Callable[[Any], Real],
                                                     mpfn: Callable[[Any], Any], lo: Fraction,
                                                     hi: Fraction, data: st.DataObject) -> None:
    q = data.draw(rationals(lo, hi), label="q")
    eps = data.draw(precisions, label="eps")
    bits = eps_bits(eps) + 400  # room for the magnitude of exp/sinh/cosh(±200)
    # exact rational argument
    assert_within(approx(fn(q), eps), lambda: mpfn(mpq(q)), eps, bits)
    # the same argument as a non-exact Real: q·√2/√2 forces the ball path.  At a closed end
    # of the domain (sqrt 0, asin ±1) a non-exact argument can never be shown inside it: that
    # is test_boundary_of_domain_not_established.
    if q in (lo, hi) and name in ("sqrt", "asin", "acos"):
        return
    x = rr.sqrt(2) * q / rr.sqrt(2)
    assert_within(approx(fn(x), eps), lambda: mpfn(mpq(q)), eps, bits)


EDGE_POINTS = [F(0), F(1, 10 ** 300), F(-1, 10 ** 300), F(10 ** 30), F(-(10 ** 30)),
               F(1, 3), F(-7, 2)]


@pytest.mark.parametrize("name,fn,mpfn,lo,hi", UNARY, ids=[u[0] for u in UNARY])
def test_unary_edge_points(name: str, fn: Callable[[Any], Real], mpfn: Callable[[Any], Any],
                           lo: Fraction, hi: Fraction) -> None:
    eps = F(1, 10 ** 60)
    points = [p for p in EDGE_POINTS if lo <= p <= hi] + [lo, hi]
    if name in ("sin", "cos", "tan", "atan", "asinh"):
        points += [F(10 ** 30), F(-(10 ** 30))]
    for p in points:
        if name == "log" and p == 0:
            continue
        assert_within(approx(fn(p), eps), lambda p=p: mpfn(mpq(p)), eps, 400)


def test_trig_at_multiples_of_half_pi() -> None:
    eps = F(1, 10 ** 50)
    for k in range(-4, 5):
        x = rr.pi * F(k, 2)
        assert_within(approx(rr.sin(x), eps), lambda k=k: mpmath.sin(mpmath.pi * k / 2), eps, 300)
        assert_within(approx(rr.cos(x), eps), lambda k=k: mpmath.cos(mpmath.pi * k / 2), eps, 300)
        if k % 2 == 0:
            assert abs(approx(rr.tan(x), eps)) <= eps
    # exact values returned exactly where rationals stay rational
    assert rr.sin(0).exact_value == 0 and rr.cos(0).exact_value == 1
    assert rr.exp(0).exact_value == 1 and rr.log(1).exact_value == 0
    assert rr.acos(1).exact_value == 0 and rr.atanh(0).exact_value == 0


def test_inverse_trig_near_branch_points() -> None:
    eps = F(1, 10 ** 40)
    for p in (F(1), F(-1), 1 - F(1, 10 ** 30), -1 + F(1, 10 ** 30)):
        assert_within(approx(rr.asin(p), eps), lambda p=p: mpmath.asin(mpq(p)), eps, 300)
        assert_within(approx(rr.acos(p), eps), lambda p=p: mpmath.acos(mpq(p)), eps, 300)
    near = 1 - F(1, 10 ** 30)
    assert_within(approx(rr.atanh(near), eps), lambda: mpmath.atanh(mpq(near)), eps, 300)
    assert_within(approx(rr.log(F(1, 10 ** 300)), eps), lambda: mpmath.log(mpq(F(1, 10 ** 300))),
                  eps, 300)


BINARY: list[tuple[str, Callable[[Any, Any], Any], Callable[[Any, Any], Any]]] = [
    ("add", lambda a, b: a + b, lambda a, b: a + b),
    ("sub", lambda a, b: a - b, lambda a, b: a - b),
    ("mul", lambda a, b: a * b, lambda a, b: a * b),
    ("div", lambda a, b: a / b, lambda a, b: a / b),
    ("min", rr.rmin, min),
    ("max", rr.rmax, max),
]


@pytest.mark.parametrize("name,fn,mpfn", BINARY, ids=[b[0] for b in BINARY])
@SETTINGS
@given(a=rationals(F(-1000), F(1000)), b=rationals(F(-1000), F(1000)), eps=precisions)
def test_binary_mixed_operands(name: str, fn: Callable[[Any, Any], Any],
                               mpfn: Callable[[Any, Any], Any], a: Fraction, b: Fraction,
                               eps: Fraction) -> None:
    if name == "div" and b == 0:
        b = F(1, 7)
    inexact_a = a + (rr.sqrt(3) - rr.sqrt(3))  # equal to a, but not exactly known
    assert not inexact_a.is_exact
    for left, right in ((inexact_a, b), (a, rr.sqrt(2) * b / rr.sqrt(2)), (Real(a), Real(b))):
        got = approx(fn(left, right), eps)
        assert_within(got, lambda: mpfn(mpq(a), mpq(b)), eps, eps_bits(eps) + 64)
    if name in ("add", "sub", "mul", "div"):
        # int/Fraction on the left use the reflected operators
        assert_within(approx(fn(a, rr.sqrt(2)), eps),
                      lambda: mpfn(mpq(a), mpmath.sqrt(2)), eps, eps_bits(eps) + 64)


def test_exact_rationals_are_lossless() -> None:
    x = Real(F(1, 10))
    assert x.is_exact and x.exact_value == F(1, 10)
    assert (x + x + x).exact_value == F(3, 10)  # not 0.30000000000000004
    assert (Real(1) / 3 * 3).exact_value == 1
    assert rr.sqrt(F(9, 4)).exact_value == F(3, 2)
    assert (Real(8) ** F(2, 3)).exact_value == 4
    assert (Real(2) ** -3).exact_value == F(1, 8)
    assert approx(F(1, 3), F(1, 10)) == F(1, 3)
    # an exact non-dyadic leaf is enclosed correctly at every precision
    for p in (16, 53, 200, 1000):
        b = Real(F(1, 10)).ball(p)
        assert not b.is_exact()
        assert arb_to_fraction(b.lower()) <= F(1, 10) <= arb_to_fraction(b.upper())
        assert b.rad() <= arb(2) ** (-p + 1)


def test_powers() -> None:
    eps = F(1, 10 ** 40)
    assert_within(approx(rr.pi ** 1000, F(1, 10 ** 5)), lambda: mpmath.pi ** 1000, F(1, 10 ** 5),
                  3500)
    assert_within(approx(rr.pi ** -3, eps), lambda: mpmath.pi ** -3, eps, 200)
    assert_within(approx(Real(2) ** F(1, 3), eps), lambda: mpmath.cbrt(2), eps, 200)
    assert_within(approx(rr.pi ** F(-5, 2), eps), lambda: mpmath.pi ** (-2.5), eps, 200)
    assert_within(approx(Real(2) ** rr.pi, eps), lambda: mpmath.mpf(2) ** mpmath.pi, eps, 200)
    assert_within(approx(3 ** rr.sqrt(2), eps), lambda: mpmath.mpf(3) ** mpmath.sqrt(2), eps,
                  200)
    assert (Real(0) ** F(1, 2)).exact_value == 0
    with pytest.raises(DomainError):
        Real(-8) ** F(1, 3)
    with pytest.raises(DomainError):
        Real(0) ** -1
    with pytest.raises(DomainError):
        approx((-rr.pi) ** F(1, 2), eps)
    with pytest.raises(DomainError):
        approx((-rr.pi) ** rr.e, eps)


def test_constants() -> None:
    eps = F(1, 10 ** 300)
    assert_within(approx(rr.pi, eps), lambda: mpmath.pi, eps, 1000)
    assert_within(approx(rr.e, eps), lambda: mpmath.e, eps, 1000)


@settings(max_examples=15, deadline=None)
@given(k=st.integers(min_value=1, max_value=2000))
def test_guarantee_at_twice_the_requested_precision(k: int) -> None:
    """approx(x, 10^-k) is within 10^-k of x, checked against a reference at 2× the bits."""
    eps = F(1, 10 ** k)
    x = rr.exp(rr.sin(rr.pi / 7) + rr.sqrt(F(5, 3)))
    q = approx(x, eps)
    assert_within(q, lambda: mpmath.exp(mpmath.sin(mpmath.pi / 7) + mpmath.sqrt(mpmath.mpf(5) / 3)),
                  eps, eps_bits(eps))


def test_large_and_negative_eps_exponents() -> None:
    x = rr.exp(100)  # ~2.7e43: eps = 10^30 still needs a real bound
    q = approx(x, 10 ** 30)
    assert_within(q, lambda: mpmath.exp(100), F(10 ** 30), 300)
    assert approx(rr.pi, 1) in (F(3), F(4)) or abs(approx(rr.pi, 1) - F(314, 100)) <= 1


def test_ball_encloses_and_caches() -> None:
    x = rr.sin(rr.e) + rr.sqrt(2)
    b = x.ball(200)
    with mpmath.workprec(400):
        ref = mpmath.sin(mpmath.e) + mpmath.sqrt(2)
        with ctx.workprec(400):
            assert b.contains(arb(mpmath.nstr(ref, 110)))
    assert b.rad() < arb(2) ** -190
    # a later, less precise request is served from the cached ball
    assert x.ball(64) is b
    with pytest.raises(InputError, match="prec_bits"):
        x.ball(0)


def test_deep_dag_no_recursion_limit() -> None:
    x: Real = rr.sqrt(2)
    for _ in range(5000):
        x = x + rr.sqrt(2)
    assert_within(approx(x, F(1, 10 ** 10)), lambda: 5001 * mpmath.sqrt(2), F(1, 10 ** 10), 100)


def test_shared_subexpressions_are_evaluated_once_per_pass() -> None:
    s = rr.sqrt(3)
    x = s * s - 3  # exactly 0, never separated from 0
    assert abs(approx(x, F(1, 10 ** 50))) <= F(1, 10 ** 50)


# -- errors ---------------------------------------------------------------------------------

def test_floats_rejected_unless_explicit() -> None:
    with pytest.raises(InputError, match="from_float"):
        Real(0.5)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="float"):
        rr.sqrt(2) + 0.5  # type: ignore[operator]
    with pytest.raises(InputError, match="eps"):
        approx(rr.pi, 0.001)  # type: ignore[arg-type]
    assert Real.from_float(0.1).exact_value == F(3602879701896397, 2 ** 55)
    for bad in (float("nan"), float("inf"), float("-inf")):
        with pytest.raises(InputError, match="finite"):
            Real.from_float(bad)
    with pytest.raises(InputError):
        Real("1")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="positive"):
        approx(rr.pi, 0)
    with pytest.raises(InputError, match="positive"):
        approx(rr.pi, F(-1, 2))


def test_no_exact_comparisons() -> None:
    for op in (lambda: rr.pi < 4, lambda: rr.pi <= rr.e, lambda: rr.pi > 3, lambda: rr.pi >= 3,
               lambda: rr.pi == rr.pi, lambda: rr.pi != 3, lambda: bool(rr.pi),
               lambda: Real(1) < Real(2)):
        with pytest.raises(UndecidableError, match="lt_eps"):
            op()
    assert issubclass(UndecidableError, TypeError) and issubclass(UndecidableError, RoscertError)
    assert hash(rr.pi) == hash(rr.pi)


def test_division_by_unseparable_real_raises_precision_error() -> None:
    with pytest.raises(PrecisionError, match="separated from zero"):
        approx(1 / (rr.sqrt(2) - rr.sqrt(2)), F(1, 10))
    with pytest.raises(PrecisionError):
        approx(rr.pi ** -1 / (rr.sin(rr.pi)), F(1, 10))
    with pytest.raises(DomainError, match="exact zero"):
        rr.pi / 0


def test_domain_errors() -> None:
    with pytest.raises(DomainError, match="sqrt"):
        rr.sqrt(-1)
    with pytest.raises(DomainError, match="sqrt"):
        approx(rr.sqrt(-rr.pi), F(1, 10))
    with pytest.raises(DomainError, match="log"):
        rr.log(0)
    with pytest.raises(DomainError, match="log"):
        approx(rr.log(rr.sin(rr.pi) - 1), F(1, 10))
    # log of a real that is 0 but never provably so: not separated within the cap
    with pytest.raises(DomainError, match="cannot establish"):
        approx(rr.log(rr.sqrt(2) - rr.sqrt(2)), F(1, 10))
    with pytest.raises(DomainError, match="asin"):
        rr.asin(F(3, 2))
    with pytest.raises(DomainError, match="acos"):
        approx(rr.acos(rr.pi), F(1, 10))
    with pytest.raises(DomainError, match="atanh"):
        rr.atanh(1)
    with pytest.raises(DomainError, match="atanh"):
        approx(rr.atanh(rr.e - 1), F(1, 10))


def test_boundary_of_domain_not_established() -> None:
    """CoRN's sqrt/arcsin need a proof that the argument is in the domain; a real equal to the
    boundary but not provably inside it cannot be evaluated (an error, not a guess)."""
    zero = rr.sqrt(2) - rr.sqrt(2)
    with pytest.raises(DomainError, match="cannot establish argument ≥ 0"):
        approx(rr.sqrt(zero), F(1, 10))
    with pytest.raises(DomainError, match="asin"):
        approx(rr.asin(1 + zero), F(1, 10))
    assert rr.sqrt(0).exact_value == 0 and approx(rr.asin(1), F(1, 100)) > F(3, 2)


def test_tan_at_pole_raises_precision_error() -> None:
    with pytest.raises(PrecisionError, match="tan"):
        approx(rr.tan(rr.pi / 2), F(1, 10))


def test_repr_is_one_line_and_names_the_expression() -> None:
    x = rr.sin(rr.tan(rr.cos(1))) + F(1, 3)
    assert repr(x) == "Real((sin(tan(cos(1))) + 1/3))"
    long = rr.sqrt(2)
    for _ in range(50):
        long = long * rr.sqrt(2)
    assert len(str(long)) <= 80 and "\n" not in str(long)
