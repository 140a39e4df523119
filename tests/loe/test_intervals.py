"""in_interval / interval_empty: each end open or closed, exact comparisons."""

from fractions import Fraction as F

import pytest

from roscert.loe import in_interval, interval_empty


@pytest.mark.parametrize(("lo_open", "hi_open", "inside"), [
    (False, False, {1, 2, 3}),
    (True, False, {2, 3}),
    (False, True, {1, 2}),
    (True, True, {2}),
])
def test_membership_at_and_between_the_ends(lo_open, hi_open, inside):
    got = {t for t in (0, 1, 2, 3, 4) if in_interval(F(t), F(1), F(3), lo_open, hi_open)}
    assert got == inside
    assert in_interval(F(5, 2), 1, 3, lo_open, hi_open)


def test_closed_by_default_and_exact():
    assert in_interval(F(1, 3), F(1, 3), F(1, 3))
    assert not in_interval(F(1, 3) + F(1, 10**30), F(1, 3), F(1, 3))


@pytest.mark.parametrize(("lo", "hi", "lo_open", "hi_open", "empty"), [
    (1, 1, False, False, False),
    (1, 1, True, False, True),
    (1, 1, False, True, True),
    (2, 1, False, False, True),
    (1, 2, True, True, False),
])
def test_empty_exactly_when_no_value_is_inside(lo, hi, lo_open, hi_open, empty):
    assert interval_empty(F(lo), F(hi), lo_open, hi_open) is empty
    # agrees with membership on the candidates lo, hi and the midpoint
    points = (F(lo), F(hi), F(lo + hi, 2))
    assert empty == (not any(in_interval(t, F(lo), F(hi), lo_open, hi_open) for t in points))
