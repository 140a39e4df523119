from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from roscert.errors import InputError
from roscert.physics import PiecewisePolynomial as PP


def test_piecewise_linear_values_and_integral_are_exact() -> None:
    v = PP.piecewise_linear([(0, 0), (1, F(1, 10)), (10, F(1, 10)), (11, 0)])
    assert v(F(1, 2)) == F(1, 20)
    assert v(5) == F(1, 10) and v(20) == 0
    x = v.integral()
    # ramp up: 1/20, cruise 9 s: 9/10, ramp down: 1/20
    assert x(11) == F(1, 20) + F(9, 10) + F(1, 20)
    assert x.degree == 2 and x.is_continuous()
    assert x.derivative() == v
    assert v.integrate(F(0), F(1)) == F(1, 20)


def test_constant_before_first_point_and_bad_input() -> None:
    v = PP.piecewise_linear([(2, 3), (4, 5)])
    assert v(0) == 3 and v(3) == 4 and v(9) == 5
    with pytest.raises(InputError, match="strictly increasing"):
        PP.piecewise_linear([(1, 0), (1, 2)])
    with pytest.raises(InputError, match="exact rational"):
        v(0.5)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="knots"):
        PP([1], [[0]])


def test_discontinuity_is_reported() -> None:
    f = PP([0, 1], [[0, 1], [5]])
    assert not f.is_continuous() and f.discontinuities() == [1]
    assert f.left_limit(F(1)) == 1 and f(1) == 5


points = st.lists(st.tuples(st.fractions(0, 20, max_denominator=7),
                            st.fractions(-5, 5, max_denominator=9)), min_size=1, max_size=6)


@given(points, points)
def test_ring_operations_match_pointwise(p: list, q: list) -> None:
    def mk(ps: list) -> PP:
        ps = sorted(dict(ps).items())
        return PP.piecewise_linear(ps)
    f, g = mk(p), mk(q)
    for t in [F(0), F(1, 3), F(7, 2), F(11), F(19, 2), F(25)]:
        assert (f + g)(t) == f(t) + g(t)
        assert (f - g)(t) == f(t) - g(t)
        assert f.scale(3)(t) == 3 * f(t)
        assert f.integral(2)(t) - 2 == f.integrate(F(0), t)
    ts = np.linspace(0, 25, 50)
    assert np.allclose(f.at_float(ts), [float(f(F(x).limit_denominator(10**9))) for x in ts],
                       atol=1e-6)


def test_value_range_finds_quadratic_vertex() -> None:
    f = PP([0], [[0, 2, -1]])   # 2s - s², max 1 at s = 1
    assert f.value_range(0, 3) == (-3, 1)
    with pytest.raises(InputError, match="degree"):
        PP([0], [[0, 0, 0, 1]]).value_range(0, 1)


def test_first_exit_and_last_entry() -> None:
    f = PP.piecewise_linear([(0, 0), (2, 2), (4, 2), (6, -2)])
    assert f.first_exit(F(0), F(-1), F(1)) == 1
    assert f.first_exit(F(2), F(1), F(3)) == F(9, 2)
    assert f.first_exit(F(0), F(-5), F(5)) is None
    assert f.last_entry(F(4), F(3, 2), F(3)) == F(3, 2)
    assert f.last_entry(F(6), F(-3), F(3)) == 0


def test_first_at_most_brackets_the_first_entry_exactly() -> None:
    import random

    rng = random.Random(4)
    tol = F(1, 1000)
    for _ in range(120):
        pts = [(F(0), F(rng.randint(-5, 5)))]
        t = F(0)
        for _ in range(rng.randint(0, 4)):
            t += F(rng.randint(1, 8), 4)
            pts.append((t, F(rng.randint(-5, 5))))
        f = PP.piecewise_linear(pts).integral(F(rng.randint(-5, 5)))  # deg 2
        start, level = F(rng.randint(0, 20), 4), F(rng.randint(-10, 10), 3)
        br = f.first_at_most(start, level, tol)
        grid = [start + F(k, 200) for k in range(0, 2000)]
        first = next((g for g in grid if f(g) <= level), None)
        if br is None:
            assert first is None
            continue
        a, b = br
        assert start <= a <= b and b - a <= tol
        assert all(f(g) > level for g in grid if g < a)       # nothing earlier is in the set
        if first is not None:
            assert a <= first
        # f reaches the level within the bracket: f(b) <= level or a crossing lies in [a, b]
        assert f.value_range(a, b)[0] <= level
    # an irrational crossing: 10 − t²/3 = 2 at t = √24
    q = PP([0], [[10, 0, F(-1, 3)]])
    a, b = q.first_at_most(0, 2, F(1, 10**6))
    assert a * a < 24 < b * b and b - a <= F(1, 10**6)
    assert q.first_at_least(0, 11) is None and q.first_at_least(0, 2) == (0, 0)
    assert q.first_at_least(5, 2) is None   # q(5) = 5/3 and q only decreases after 0
