"""Field protocol: REALS (exact) and BallField (arb intervals, BranchUndecided)."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import mpmath
import pytest
from flint import arb
from hypothesis import given, settings
from hypothesis import strategies as st

import roscert.reals as rr
from roscert.errors import BranchUndecided, DomainError, InputError, PrecisionError, RoscertError
from roscert.reals import REALS, BallField, Field, approx
from roscert.reals._approx import arb_to_fraction

F = Fraction


def generic_expression(f: Field[Any], x: Any, y: Any) -> Any:
    """A handler-like computation written once against the Field protocol."""
    r = f.sqrt(f.add(f.mul(x, x), f.mul(y, y)))
    th = f.atan2(y, x)
    return f.add(f.div(r, f.const(F(1, 10))), f.abs(f.mul(th, f.const(2)))), \
        f.is_negative(y), f.sign(x)


def test_same_code_on_reals_and_balls() -> None:
    value, neg, sgn = generic_expression(REALS, F(3), F(-4))
    assert not isinstance(value, arb) and neg is True and sgn == 1
    ball_field = BallField(128)
    bvalue, bneg, bsgn = generic_expression(ball_field, ball_field.const(3), ball_field.const(-4))
    assert bneg is True and bsgn == 1
    q = approx(value, F(1, 10 ** 30))
    assert arb_to_fraction(bvalue.lower()) <= q <= arb_to_fraction(bvalue.upper())
    assert bvalue.rad() < arb(2) ** -100
    with mpmath.workprec(300):
        ref = 50 + 2 * abs(mpmath.atan2(-4, 3))
        assert abs(mpmath.mpf(q.numerator) / q.denominator - ref) < mpmath.mpf(10) ** -29


@settings(max_examples=30, deadline=None)
@given(x=st.fractions(-10, 10, max_denominator=1000), y=st.fractions(-10, 10, max_denominator=1000),
       w=st.fractions(0, F(1, 100), max_denominator=1000))
def test_ball_atan2_encloses_polar_theta_on_the_box(x: Fraction, y: Fraction, w: Fraction) -> None:
    f = BallField(96)
    bx = f.const(x - w).union(f.const(x + w))
    by = f.const(y - w).union(f.const(y + w))
    try:
        th = f.atan2(by, bx)
    except BranchUndecided:
        # only near the origin or the negative x-axis
        assert (x - w <= 0) and (y - w <= 0 <= y + w)
        return
    for cx in (x - w, x, x + w):
        for cy in (y - w, y, y + w):
            q = approx(rr.atan2(cy, cx), F(1, 10 ** 20))
            assert arb_to_fraction(th.lower()) - F(1, 10 ** 20) <= q
            assert q <= arb_to_fraction(th.upper()) + F(1, 10 ** 20)


def test_ball_decisions_raise_branch_undecided() -> None:
    f = BallField(64)
    straddle = arb("0 +/- 0.5")
    with pytest.raises(BranchUndecided):
        f.sign(straddle)
    with pytest.raises(BranchUndecided):
        f.is_negative(straddle)
    with pytest.raises(BranchUndecided):
        f.div(f.const(1), straddle)
    with pytest.raises(BranchUndecided):
        f.sqrt(arb("0 +/- 0.1"))
    with pytest.raises(BranchUndecided):
        f.atan2(arb("0 +/- 0.1"), arb(-1))
    with pytest.raises(DomainError):
        f.sqrt(arb(-1))
    with pytest.raises(DomainError):
        f.div(arb(1), arb(0))
    assert f.sign(arb(0)) == 0 and f.sign(arb(-2)) == -1 and not f.is_negative(arb(0))
    # the origin is exact: ROSCoq's polarTheta gives π/2 there
    with f.context():
        assert f.atan2(arb(0), arb(0)).contains(arb.pi() / 2)
        assert f.atan2(arb(0), arb(-1)).contains(arb.pi())
    assert issubclass(BranchUndecided, RoscertError)
    with pytest.raises(InputError, match="prec"):
        BallField(2)
    with pytest.raises(InputError, match="float"):
        f.const(0.5)  # type: ignore[arg-type]


def test_ball_field_precision_and_context() -> None:
    lo, hi = BallField(30), BallField(300)
    assert lo.const(F(1, 3)).rad() > hi.const(F(1, 3)).rad()
    with hi.context():
        x = hi.const(F(1, 3)) * 3
    assert x.contains(1) and x.rad() < arb(2) ** -290
    assert BallField(64) == BallField(64) and hash(BallField(64)) == hash(BallField(64))
    with hi.context():
        assert hi.ball(rr.pi).overlaps(arb.pi()) and hi.ball(rr.pi).rad() < arb(2) ** -290


def test_reals_field_decisions() -> None:
    assert REALS.sign(rr.pi - 3) == 1 and REALS.sign(rr.Real(0)) == 0
    assert REALS.sign(3 - rr.pi) == -1 and REALS.is_negative(rr.Real(F(-1, 7)))
    with pytest.raises(PrecisionError, match="separated from zero"):
        REALS.sign(rr.sin(rr.pi))
    assert REALS.const(F(1, 10)).exact_value == F(1, 10)
    assert REALS.tapprox(rr.pi, 1000, F(1, 10 ** 4)).exact_value == F(3142, 1000)
    ball_t = BallField(64).tapprox(BallField(64).ball(rr.pi), 1000, F(1, 10 ** 4))
    assert arb_to_fraction(ball_t.lower()) <= F(3142, 1000) <= arb_to_fraction(ball_t.upper())
    half_pi = approx(REALS.atan2(REALS.const(0), REALS.const(0)), F(1, 10 ** 9))
    assert abs(half_pi - F(157079632679, 10 ** 11)) < F(1, 10 ** 9)
