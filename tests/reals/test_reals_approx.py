"""tapprox (simpleApproximate), Q2Zapprox, R2ZApprox, simple_approximate_err, lt_eps, qsign
(spec §2.4, §4.4)."""

from __future__ import annotations

from fractions import Fraction

import pytest
from flint import arb, ctx
from hypothesis import given, settings
from hypothesis import strategies as st

import roscert.reals as rr
from roscert.errors import BranchUndecided, InputError, PrecisionError
from roscert.geometry import Cart2D, norm, polar_theta
from roscert.reals import (
    lt_eps,
    q2z_approx,
    qsign,
    r2z_approx,
    simple_approximate_err,
    tapprox,
)
from roscert.reals._approx import arb_to_fraction

F = Fraction
ROTSPEED, LINSPEED, DEL_RES, DEL_EPS = F(1, 2), F(1, 10), 1000, F(1, 10000)

# spec §2.4 test vectors: target -> (rotation delay, translation delay)
VECTORS = [
    ((1, 1), F(1571, 1000), F(7071, 500)),
    ((-1, 1), F(589, 125), F(7071, 500)),
    ((-1, -1), F(589, 125), F(7071, 500)),
    ((-2, 0), F(6283, 1000), F(20)),
    ((0, -3), F(1571, 500), F(30)),
    ((0, 0), F(1571, 500), F(0)),
]


@pytest.mark.parametrize("target,rot,trans", VECTORS)
def test_spec_test_vectors(target: tuple[int, int], rot: Fraction, trans: Fraction) -> None:
    c = Cart2D(F(target[0]), F(target[1]))
    assert tapprox(abs(polar_theta(c)) / ROTSPEED, DEL_RES, DEL_EPS) == rot
    assert tapprox(norm(c) / LINSPEED, DEL_RES, DEL_EPS) == trans


def test_q2z_approx_rounds_halves_down() -> None:
    assert q2z_approx(F(5, 2)) == 2 and q2z_approx(F(-5, 2)) == -3
    assert q2z_approx(F(7, 3)) == 2 and q2z_approx(F(8, 3)) == 3
    assert q2z_approx(4) == 4 and q2z_approx(F(-1, 3)) == 0
    with pytest.raises(InputError):
        q2z_approx(2.5)  # type: ignore[arg-type]


@settings(max_examples=40, deadline=None)
@given(q=st.fractions(min_value=-1000, max_value=1000, max_denominator=1000))
def test_q2z_error_at_most_half(q: Fraction) -> None:
    assert abs(q - q2z_approx(q)) <= F(1, 2)


@settings(max_examples=30, deadline=None)
@given(num=st.integers(-10 ** 6, 10 ** 6), den=st.integers(1, 10 ** 4),
       eps=st.fractions(min_value=F(1, 10 ** 6), max_value=F(1, 2), max_denominator=10 ** 6),
       k=st.integers(1, 5000))
def test_tapprox_spec(num: int, den: int, eps: Fraction, k: int) -> None:
    """simpleApproximateSpec: |r − tapprox r den ε| ≤ (ε + 1/2)/den, denominator divides den."""
    r = rr.sqrt(k) * F(num, 997)
    t = tapprox(r, den, eps)
    assert (t * den).denominator == 1
    err_bound = simple_approximate_err(den, eps)
    assert err_bound == (eps + F(1, 2)) / den
    assert lt_eps(abs(r - t), err_bound + F(1, 10 ** 30), F(1, 10 ** 30))
    # R2ZApprox: within ε + 1/2
    z = r2z_approx(r * den, eps)
    assert lt_eps(abs(r * den - z), eps + F(1, 2) + F(1, 10 ** 30), F(1, 10 ** 30))


def test_tapprox_follows_each_calls_eps_and_den() -> None:
    """The hot path remembers the last (eps, den): alternating requests still get their own."""
    r = rr.sqrt(2) * 100
    coarse, fine = F(1, 10), F(1, 10 ** 40)
    for _ in range(2):
        for den, eps in ((1000, coarse), (1000, fine), (10 ** 30, fine), (7, coarse)):
            t = tapprox(r, den, eps)
            assert (t * den).denominator == 1
            bound = simple_approximate_err(den, eps)
            assert lt_eps(abs(r - t), bound + F(1, 10 ** 80), F(1, 10 ** 80))
    # √2·100 = 141.421356237309504880168872420969807…: to 10^-30, rounded to nearest
    assert tapprox(r, 10 ** 30, fine) == F(141421356237309504880168872420970, 10 ** 30)


def test_tapprox_and_friends_validate() -> None:
    with pytest.raises(InputError, match="den"):
        tapprox(rr.pi, 0, F(1, 10))
    with pytest.raises(InputError, match="eps"):
        tapprox(rr.pi, 10, 0)
    with pytest.raises(InputError, match="eps"):
        simple_approximate_err(10, 0.1)  # type: ignore[arg-type]


@settings(max_examples=30, deadline=None)
@given(lo=st.fractions(min_value=-50, max_value=50, max_denominator=10 ** 4),
       width=st.fractions(min_value=0, max_value=F(1, 10), max_denominator=10 ** 4),
       den=st.integers(1, 1000),
       eps=st.fractions(min_value=F(1, 10 ** 4), max_value=F(1, 3), max_denominator=10 ** 4),
       s=st.fractions(min_value=0, max_value=1, max_denominator=1000))
def test_tapprox_on_balls_contains_every_result(lo: Fraction, width: Fraction, den: int,
                                                eps: Fraction, s: Fraction) -> None:
    """Every x in the ball and every admissible approximation q of x·den give a tapprox result
    inside the ball version's result."""
    with ctx.workprec(80):
        hi = lo + width
        field = rr.BallField(80)
        ball = field.const(lo).union(field.const(hi))
        out = tapprox(ball, den, eps)
        b_lo, b_hi = arb_to_fraction(ball.lower()), arb_to_fraction(ball.upper())
        o_lo, o_hi = arb_to_fraction(out.lower()), arb_to_fraction(out.upper())
        for x in (b_lo, b_hi, b_lo + (b_hi - b_lo) * s):
            for q in (x * den - eps, x * den + eps, x * den):
                assert o_lo <= F(q2z_approx(q), den) <= o_hi
    with pytest.raises(BranchUndecided):
        tapprox(arb("inf"), 10, F(1, 10))


def test_lt_eps_semantics() -> None:
    eps = F(1, 1000)
    # True ⇒ a < b
    assert lt_eps(rr.pi, F(22, 7), eps)
    assert lt_eps(3, rr.pi, eps)
    # False ⇒ a ≥ b − eps
    assert not lt_eps(F(22, 7), rr.pi, eps)
    # equal (never exactly decidable): must answer False (a ≥ b − eps holds, a < b does not)
    assert not lt_eps(rr.pi, rr.pi, eps)
    assert not lt_eps(rr.sqrt(2) * rr.sqrt(2), 2, eps)
    # within eps: either answer is allowed, but it terminates
    lt_eps(rr.pi, rr.pi + F(1, 10 ** 6), eps)
    # exact rationals decide exactly
    assert lt_eps(1, 2, eps) and not lt_eps(2, 2, eps)
    with pytest.raises(InputError, match="eps"):
        lt_eps(rr.pi, 4, 0)
    with pytest.raises(PrecisionError):
        lt_eps(1 / (rr.pi - rr.pi), 1, eps)


@settings(max_examples=40, deadline=None)
@given(a=st.fractions(-10, 10, max_denominator=1000), d=st.fractions(-1, 1, max_denominator=10 ** 6),
       k=st.integers(1, 30))
def test_lt_eps_guarantees(a: Fraction, d: Fraction, k: int) -> None:
    eps = F(1, 2 ** k)
    x = rr.sqrt(2) * a / rr.sqrt(2)  # a, as a non-exact real
    b = a + d
    if lt_eps(x, b, eps):
        assert a < b
    else:
        assert a >= b - eps


def test_qsign() -> None:
    assert qsign(F(-1, 3), 5) == -5 and qsign(0, 5) == 5 and qsign(F(1, 3), 5) == 5
    assert qsign(rr.Real(-2), F(1, 2)) == F(-1, 2)
    assert qsign(-rr.pi, 1) == -1  # separable from zero
    with pytest.raises(PrecisionError):
        qsign(rr.sin(rr.pi), 1)  # 0, never provably so
    assert qsign(arb(-1), 1) == -1 and qsign(arb(0), 1) == 1
    with pytest.raises(BranchUndecided):
        qsign(arb("0 +/- 0.1"), 1)
