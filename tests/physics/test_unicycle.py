from fractions import Fraction as F

import mpmath
import numpy as np
import pytest
from flint import arb

from roscert.errors import SpecError
from roscert.physics import ICreate, PolynomialPath, check_icreate_physics
from roscert.physics import PiecewisePolynomial as PP


def _ref_pose(v: PP, w: PP, t: float) -> tuple[float, float]:
    """Independent reference: mpmath quadrature of the heading and position ODE."""
    mpmath.mp.dps = 30
    theta = w.integral()
    knots = sorted({float(k) for k in set(v.knots) | set(w.knots) if k < t} | {0.0, t})
    def th(s: float) -> mpmath.mpf:
        return mpmath.mpf(float(theta(F(float(s)).limit_denominator(10**12))))
    x = y = mpmath.mpf(0)
    for a, b in zip(knots, knots[1:], strict=False):
        x += mpmath.quad(lambda s: float(v(F(float(s)).limit_denominator(10**12))) * mpmath.cos(th(s)),
                         [a, b])
        y += mpmath.quad(lambda s: float(v(F(float(s)).limit_denominator(10**12))) * mpmath.sin(th(s)),
                         [a, b])
    return float(x), float(y)


def test_straight_and_arc_closed_forms() -> None:
    # ramp to 1/2 m/s in 1 s, hold 2 s, ramp down in 1 s: x = 1/4 + 1 + 1/4
    v = PP.piecewise_linear([(0, 0), (1, F(1, 2)), (3, F(1, 2)), (4, 0)])
    ic = ICreate.from_velocities(v, PP.constant(0))
    x, y, th = ic.pose(F(5))
    assert x.contains(arb(3) / 2) and y.contains(0) and th == 0 and x.rad() < 1e-30
    # constant v = 1, omega = 1: unit circle arc, x = sin t, y = 1 - cos t
    ic = ICreate.from_velocities(PP.constant(1), PP.constant(1))
    x, y, _ = ic.pose(F(3))
    assert x.overlaps(arb(3).sin()) and y.overlaps(1 - arb(3).cos())


def test_ramping_omega_uses_validated_quadrature_and_matches_reference() -> None:
    v = PP.piecewise_linear([(0, 0), (F(1, 5), F(1, 2)), (3, F(1, 2)), (F(16, 5), 0)])
    w = PP.piecewise_linear([(0, 0), (F(1, 2), F(1, 2)), (2, F(1, 2)), (F(5, 2), -F(1, 4)),
                             (F(11, 4), 0)])
    ic = ICreate.from_velocities(v, w)
    assert ic.theta.degree == 2
    for t in (F(1, 3), F(2), F(23, 10), F(4)):
        x, y, _ = ic.pose(t)
        rx, ry = _ref_pose(v, w, float(t))
        assert abs(float(x.mid()) - rx) < 1e-9 and abs(float(y.mid()) - ry) < 1e-9
        assert x.rad() < 1e-25 and y.rad() < 1e-25
        fx, fy = ic.position.at_float([float(t)])
        assert abs(fx[0] - rx) < 1e-9 and abs(fy[0] - ry) < 1e-9
    xs, ys = ic.position.at_float(np.linspace(0, 4, 9))
    assert xs.shape == (9,) and ys.shape == (9,)
    assert check_icreate_physics(ic) == []


def test_check_icreate_physics_finds_wrong_records() -> None:
    v = PP.piecewise_linear([(0, 0), (1, 1)])
    w = PP.piecewise_linear([(0, 0), (1, F(1, 2))])
    good = ICreate.from_velocities(v, w)
    bad_theta = ICreate(v, w, w.integral().scale(2), good.position)
    axioms = {x.axiom for x in check_icreate_physics(bad_theta)}
    assert "iCreate.theta'=omega" in axioms
    # a straight-line position while the robot turns: x' = v cos θ fails
    straight = PolynomialPath(v.integral(), PP.constant(0))
    bad_pos = ICreate(v, w, w.integral(), straight)
    axioms = {x.axiom for x in check_icreate_physics(bad_pos)}
    assert "iCreate.y'=linVel*sin(theta)" in axioms
    moving = ICreate(PP.constant(1), w, w.integral(), good.position)
    assert any(x.axiom == "iCreate.initial" for x in check_icreate_physics(moving))
    with pytest.raises(SpecError, match="jumps"):
        ICreate.from_velocities(PP([0, 1], [[0], [1]]), w)
