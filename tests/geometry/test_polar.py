"""roscert.geometry polar coordinates and the target frame (spec §2.4, §2.5, §4.2)."""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import mpmath
import pytest
from flint import arb
from hypothesis import given, settings
from hypothesis import strategies as st

import roscert.reals as rr
from roscert.errors import BranchUndecided, DomainError
from roscert.geometry import (
    Cart2D,
    Polar2D,
    cart2polar,
    norm,
    polar2cart,
    polar_theta,
    polar_theta_sign,
    rotate_origin_towards,
)
from roscert.reals import BallField, approx, lt_eps
from roscert.reals._approx import arb_to_fraction

F = Fraction
EPS = F(1, 10 ** 30)


def close(x: object, ref: Callable[[], object], eps: Fraction = EPS) -> bool:
    """|x − ref()| ≤ eps with the mpmath reference evaluated at 300 bits."""
    q = approx(x, eps)  # type: ignore[arg-type]
    with mpmath.workprec(300):
        diff = abs(mpmath.mpf(q.numerator) / q.denominator - ref())  # type: ignore[operator]
        return bool(diff <= mpmath.mpf(eps.numerator) / eps.denominator * 2)


@pytest.mark.parametrize("x,y,theta", [
    (1, 1, "pi/4"), (-1, 1, "3*pi/4"), (-1, -1, "-3*pi/4"), (-2, 0, "pi"), (0, -3, "-pi/2"),
    (0, 0, "pi/2"), (0, 5, "pi/2"), (3, 0, "0"),
])
def test_polar_theta_branches(x: int, y: int, theta: str) -> None:
    """Spec §2.4 polarTheta, including the origin ↦ π/2 and the negative x-axis ↦ π."""
    got = polar_theta(Cart2D(F(x), F(y)))
    want = rr.parse_expr(theta)
    assert lt_eps(abs(got - want), EPS, EPS)


@settings(max_examples=40, deadline=None)
@given(x=st.fractions(-100, 100, max_denominator=1000), y=st.fractions(-100, 100, max_denominator=1000))
def test_polar_theta_range_and_sign(x: Fraction, y: Fraction) -> None:
    c = Cart2D(x, y)
    th = polar_theta(c)
    # Cart2PolarAngleRange: −π ≤ θ ≤ π
    assert lt_eps(-rr.pi - EPS, th, EPS) and lt_eps(th, rr.pi + EPS, EPS)
    # polarθSignCorr1: |θ|·sign = θ
    s = polar_theta_sign(c)
    assert s in (1, -1) and s == (-1 if y < 0 else 1)
    assert lt_eps(abs(abs(th) * s - th), EPS, EPS)
    if (x, y) != (0, 0):
        assert close(th, lambda: mpmath.atan2(mpmath.mpf(y.numerator) / y.denominator,
                                              mpmath.mpf(x.numerator) / x.denominator))
        # Cart2Polar2CartID: back to the same point
        back = polar2cart(cart2polar(c))
        assert lt_eps(abs(back.x - x) + abs(back.y - y), EPS, EPS)


def test_norm_exact_and_real() -> None:
    assert norm(Cart2D(F(3), F(4))).exact_value == 5
    assert close(norm(Cart2D(F(1), F(1))), lambda: mpmath.sqrt(2))
    assert close(norm(Cart2D(rr.pi, rr.e)), lambda: mpmath.hypot(mpmath.pi, mpmath.e))
    p = cart2polar(Cart2D(F(-2), F(0)))
    assert isinstance(p, Polar2D) and p.rad.exact_value == 2 and close(p.theta, lambda: mpmath.pi)


def test_rotate_origin_towards() -> None:
    """Spec §2.5: X' = u_x·x + u_y·y, Y' = u_x·y − u_y·x with u = target/|target|."""
    target = Cart2D(F(3), F(4))
    on_axis = rotate_origin_towards(target, target)
    assert on_axis.x.exact_value == 5 and on_axis.y.exact_value == 0
    left = rotate_origin_towards(target, Cart2D(F(-4), F(3)))
    assert left.x.exact_value == 0 and left.y.exact_value == 5
    p = rotate_origin_towards(Cart2D(F(1), F(1)), Cart2D(F(1), F(0)))
    assert close(p.x, lambda: 1 / mpmath.sqrt(2)) and close(p.y, lambda: -1 / mpmath.sqrt(2))
    with pytest.raises(DomainError, match="origin"):
        rotate_origin_towards(Cart2D(F(0), F(0)), Cart2D(F(1), F(1)))


def test_geometry_on_balls() -> None:
    f = BallField(100)
    box = Cart2D(f.const(1).union(f.const(F(11, 10))), f.const(1))
    with f.context():
        th = polar_theta(box)
        n = norm(box)
    lo, hi = arb_to_fraction(th.lower()), arb_to_fraction(th.upper())
    for x in (F(1), F(21, 20), F(11, 10)):
        q = approx(polar_theta(Cart2D(x, F(1))), F(1, 10 ** 20))
        assert lo - F(1, 10 ** 20) <= q <= hi + F(1, 10 ** 20)
    assert arb_to_fraction(n.lower()) <= F(14142, 10000) and F(14866, 10000) <= arb_to_fraction(n.upper())
    assert polar_theta_sign(box) == 1
    with pytest.raises(BranchUndecided):
        polar_theta(Cart2D(arb(-1), arb("0 +/- 0.01")))
    with pytest.raises(BranchUndecided):
        polar_theta_sign(Cart2D(arb(1), arb("0 +/- 0.01")))
    assert polar_theta_sign(Cart2D(arb(1), arb(-1)), f) == -1
    r = rotate_origin_towards(Cart2D(f.const(3), f.const(4)), Cart2D(f.const(3), f.const(4)))
    assert r.x.contains(5) and r.y.contains(0)
