"""Float ↔ rational conversions and the ROS type mappings (no ROS needed)."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from roscert.errors import InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.ros._convert import (
    OdomSample,
    float_to_rational,
    odometry_sample,
    pose_stamped_cart2d,
    rational_to_float,
    twist_polar2d,
    vector3_cart2d,
    vector3_polar2d,
)

finite = st.floats(allow_nan=False, allow_infinity=False)


@given(finite)
def test_float_to_rational_is_exact(x: float) -> None:
    q = float_to_rational(x)
    assert float(q) == x and q == Fraction(x)
    assert q.denominator & (q.denominator - 1) == 0  # dyadic: the binary64 value itself


@given(finite.filter(lambda v: abs(v) < 1e12), st.sampled_from([1, 10, 1000, 10**6]))
def test_resolution_rounds_to_nearest_grid_point(x: float, res: int) -> None:
    q = float_to_rational(x, resolution=res)
    assert (q * res).denominator == 1
    assert abs(q - Fraction(x)) <= Fraction(1, 2 * res)


def test_decimal_floats_are_not_decimal_rationals() -> None:
    # 0.1 as float64 is not 1/10; exact conversion keeps the binary value, a grid makes it 1/10
    assert float_to_rational(0.1) != Fraction(1, 10)
    assert float_to_rational(0.1, resolution=1000) == Fraction(1, 10)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_rejected(bad: float) -> None:
    with pytest.raises(InputError, match="finite"):
        float_to_rational(bad, field="x")


def test_rational_to_float_rounds_correctly_and_rejects_overflow() -> None:
    assert rational_to_float(Fraction(1, 3)) == 1 / 3
    with pytest.raises(InputError):
        rational_to_float(Fraction(10**400))


@given(finite, finite)
def test_vector3_round_trips(x: float, y: float) -> None:
    for codec, make in ((vector3_cart2d(), Cart2D), (vector3_polar2d(), Polar2D)):
        p = make(Fraction(x), Fraction(y))
        assert codec.from_ros(codec.to_ros(p)) == p


def test_twist_layout_and_rejects_other_components() -> None:
    c = twist_polar2d()
    d = c.to_ros(Polar2D(Fraction(1, 4), Fraction(-1, 2)))
    assert d["linear"]["x"] == 0.25 and d["angular"]["z"] == -0.5
    assert c.from_ros(d) == Polar2D(Fraction(1, 4), Fraction(-1, 2))
    d["linear"]["y"] = 0.1
    with pytest.raises(InputError, match="linear.y"):
        c.from_ros(d)


def test_goal_frames() -> None:
    c = pose_stamped_cart2d(resolution=1000)
    d = c.to_ros(Cart2D(Fraction(1), Fraction(-1, 3)))
    assert c.from_ros(d) == Cart2D(Fraction(1), Fraction(-333, 1000))
    d["header"]["frame_id"] = "base_link"
    with pytest.raises(InputError, match="frame"):
        c.from_ros(d)


def test_odometry_round_trip_with_yaw() -> None:
    c = odometry_sample(resolution=10**9)
    s = OdomSample(Fraction(1, 2), Fraction(-3, 4), Fraction(3, 10), Fraction(1, 10),
                   Fraction(-1, 5), 1_500_000_000)
    back = c.from_ros(c.to_ros(s))
    assert (back.x, back.y, back.v, back.omega, back.stamp_ns) == (s.x, s.y, s.v, s.omega,
                                                                  s.stamp_ns)
    assert abs(back.theta - s.theta) <= Fraction(1, 10**9)
