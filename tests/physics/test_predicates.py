from fractions import Fraction as F

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roscert.errors import InputError
from roscert.physics import PiecewisePolynomial as PP
from roscert.physics import (
    between,
    changes_to,
    changes_to_witness,
    in_between_r,
    nbd_around,
    no_sign_change_during,
)


def test_scalar_predicates() -> None:
    assert between(F(5), F(0), F(4), F(1))          # up to max(0, 5)
    assert not between(F(-2), F(0), F(4), F(1))
    assert between(F(-1), F(0), F(0), F(1))
    assert in_between_r(F(2), F(3), F(1)) and not in_between_r(F(4), F(3), F(1))
    assert nbd_around(F(1), F(1, 2)) == (F(1, 2), F(3, 2))
    with pytest.raises(InputError):
        nbd_around(F(1), F(-1))


def test_no_sign_change() -> None:
    f = PP.piecewise_linear([(0, 1), (2, -1)])
    assert no_sign_change_during(f, F(0), F(1))
    assert not no_sign_change_during(f, F(0), F(2))


def test_changes_to_ramp() -> None:
    # ramp from 0 to 1 over [1, 2], then constant 1
    f = PP.piecewise_linear([(1, 0), (2, 1)])
    assert changes_to(f, 1, 10, 1, 1, 0)
    assert changes_to_witness(f, 1, 10, 1, 1, 0) == 2
    assert not changes_to(f, 1, 10, 1, F(1, 2), 0)            # too slow for reacTime 1/2
    assert changes_to(f, 1, 10, 1, F(1, 2), F(1, 2))          # but within eps by 3/2
    assert changes_to(f, 1, F(3, 2), 1, 1, 0)                 # t < tr: clause (i) vacuous
    assert not changes_to(f, 1, 10, 2, 1, 0)                  # never reaches 2
    # overshoot beyond the widened bounds breaks clause (ii)
    g = PP.piecewise_linear([(1, 0), (F(3, 2), 2), (2, 1)])
    assert not changes_to(g, 1, 10, 1, 1, F(1, 2))
    assert changes_to(g, 1, 10, 1, 1, 1)
    # leaving the band after settling breaks clause (i)
    h = PP.piecewise_linear([(1, 0), (2, 1), (5, 1), (6, 0)])
    assert not changes_to(h, 1, 10, 1, 1, F(1, 10))
    assert changes_to(h, 1, 5, 1, 1, F(1, 10))


def _brute(f: PP, tm: F, t: F, v: F, r: F, eps: F, n: int = 240) -> bool:
    """changesTo by search over a fine rational grid of candidate tr and sample s."""
    grid = sorted({tm + r * F(k, n) for k in range(n + 1)} | set(f.knots))
    samples = sorted({tm + (t - tm) * F(k, n) for k in range(n + 1)} | set(f.knots))
    f0 = f(tm)
    for tr in grid:
        if not tm <= tr <= tm + r:
            continue
        if all(abs(f(s) - v) <= eps for s in samples if tr <= s <= t) and all(
                between(f(s), f0, v, eps) for s in samples if tm <= s <= tr):
            return True
    return False


@settings(max_examples=60, deadline=None)
@given(st.lists(st.fractions(-2, 2, max_denominator=4), min_size=2, max_size=5),
       st.fractions(-2, 2, max_denominator=4), st.sampled_from([F(0), F(1, 4), F(1, 2)]),
       st.sampled_from([F(1, 2), F(1), F(2)]))
def test_changes_to_agrees_with_grid_search(vals: list, v: F, eps: F, r: F) -> None:
    f = PP.piecewise_linear([(k, x) for k, x in enumerate(vals)])
    t = F(len(vals))
    got = changes_to(f, 0, t, v, r, eps)
    # soundness of "False": no witness on a grid containing every knot either
    assert got or not _brute(f, F(0), t, v, r, eps)
    if got:  # the witness satisfies both clauses exactly
        tr = changes_to_witness(f, 0, t, v, r, eps)
        assert tr is not None and 0 <= tr <= r
        lo, hi = f.value_range(0, tr)
        assert min(f(0), v - eps) <= lo and hi <= max(f(0), v + eps)
        if tr <= t:
            lo, hi = f.value_range(tr, t)
            assert v - eps <= lo and hi <= v + eps
