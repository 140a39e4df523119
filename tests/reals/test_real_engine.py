"""The evaluation engine: eager enclosures, predicted passes, the rational ``approx`` returns,
exact leaves, shared integer leaves, recursive and topological passes."""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from typing import Any

import mpmath
import pytest
from flint import ctx
from hypothesis import given, settings
from hypothesis import strategies as st
from reals_ref import assert_within

import roscert.reals as rr
from roscert.errors import DomainError
from roscert.reals import Real, approx, q2z_approx, r2z_approx
from roscert.reals import _real as R

F = Fraction
mp = mpmath


@pytest.fixture
def passes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The working precision of every evaluation pass run while the test runs."""
    seen: list[int] = []
    original = R._pass

    def spy(root: Real, p: int) -> None:
        seen.append(p)
        original(root, p)

    monkeypatch.setattr(R, "_pass", spy)
    return seen


@pytest.mark.parametrize("build,ref", [
    (lambda: rr.atan2(1, 1) / F(1, 2), lambda: mp.pi / 2),
    (lambda: rr.sqrt(2) / F(1, 10), lambda: 10 * mp.sqrt(2)),
    (lambda: rr.exp(rr.sin(rr.pi / 7)), lambda: mp.exp(mp.sin(mp.pi / 7))),
], ids=["atan2/half", "sqrt/tenth", "exp-sin"])
def test_robot_sized_requests_need_no_pass(build: Callable[[], Real], ref: Callable[[], Any],
                                           passes: list[int]) -> None:
    """ε = 10⁻⁷ (a robot's delEps scale) is met by the enclosure made when the node is built."""
    eps = F(1, 10 ** 7)
    q = approx(build(), eps)
    assert passes == []
    assert_within(q, ref, eps, 64)


@pytest.mark.parametrize("build,ref", [
    (lambda: rr.exp(rr.pi * rr.sqrt(2011)), lambda: mp.exp(mp.pi * mp.sqrt(2011))),
    (lambda: rr.pi ** 1000, lambda: mp.pi ** 1000),
    (lambda: rr.atanh(1 - rr.atanh(1 - rr.atanh(1 - rr.atanh(1 / rr.pi)))),
     lambda: mp.atanh(1 - mp.atanh(1 - mp.atanh(1 - mp.atanh(1 / mp.pi))))),
    (lambda: rr.exp(-rr.exp(rr.sqrt(30))), lambda: mp.exp(-mp.exp(mp.sqrt(30)))),
], ids=["C04", "C07", "C06", "tiny"])
def test_many_digits_take_one_predicted_pass(build: Callable[[], Real], ref: Callable[[], Any],
                                             passes: list[int]) -> None:
    """The eager enclosure's radius predicts the precision: one pass, a few guard bits above
    the bits the result needs (magnitude and accuracy loss included)."""
    eps = F(1, 10 ** 1000)
    x = build()
    q = approx(x, eps)
    assert len(passes) == 1
    assert_within(q, ref, eps, 3400 + max(0, R._magnitude(x._ball)))


def test_rational_is_short_even_after_a_precise_pass() -> None:
    x = rr.sqrt(2)
    x.ball(20000)  # a cached 20,000-bit ball
    q = approx(x, F(1, 1000))  # 2^-10 ≤ 1/1000: rounded to the 2^-10 grid
    assert q.denominator <= 1 << 10
    assert_within(q, lambda: mp.sqrt(2), F(1, 1000), 64)


@settings(max_examples=30, deadline=None)
@given(k=st.integers(1, 5000), num=st.integers(-10 ** 6, 10 ** 6),
       digits=st.integers(1, 300))
def test_approx_is_a_normalised_dyadic_within_eps(k: int, num: int, digits: int) -> None:
    eps = F(1, 10 ** digits)
    q = approx(rr.sqrt(k) * F(num, 997) + rr.pi, eps)
    den = q.denominator
    assert den & (den - 1) == 0  # a power of two
    assert (q.numerator, den) == (F(q.numerator, den).numerator, F(q.numerator, den).denominator)
    assert hash(q) == hash(F(q.numerator, den))
    assert_within(q, lambda: mp.sqrt(k) * num / 997 + mp.pi, eps, 4 * digits)


def test_approx_does_not_depend_on_the_callers_precision() -> None:
    """The same program gives the same rational in the verifier (inside a BallField context)
    and on the robot (default context)."""
    def program() -> Fraction:
        return approx(rr.atan2(3, -7) / F(1, 2) + rr.sqrt(F(2, 3)), F(1, 10 ** 30))

    plain = program()
    for prec in (20, 53, 200, 3000):
        with ctx.workprec(prec):
            assert program() == plain
            assert ctx.prec == prec  # building and evaluating restore the caller's precision


def test_dyadic_leaf_wider_than_the_working_precision_is_exact() -> None:
    v = F(2 ** 300 + 1, 32)
    leaf = Real(v)
    with ctx.workprec(53):
        ball = leaf.ball(53)
        assert ball.is_exact()
        q = approx(rr.sqrt(leaf), F(1, 10 ** 100))
    assert_within(q, lambda: mp.sqrt(mp.mpf(2 ** 300 + 1) / 32), F(1, 10 ** 100), 800)


@pytest.mark.parametrize("n", [R._RECURSIVE_DEPTH // 2, R._RECURSIVE_DEPTH // 2 + 1, 700])
def test_recursive_and_topological_passes_agree(n: int) -> None:
    """Shallow DAGs are evaluated recursively, deep ones over a topological order; both give
    the guaranteed answer (x ↦ x/2 + √2 iterated n times from 0, a shared √2 leaf)."""
    s = rr.sqrt(2)
    x: Real = Real(0)
    for _ in range(n):
        x = x * F(1, 2) + s
    assert x._depth == 2 * n - 1  # 0/2 + √2 folds to √2, then a product and a sum per step
    eps = F(1, 10 ** 200)
    # closed form: 2√2 (1 − 2^-n)
    assert_within(approx(x, eps), lambda: 2 * mp.sqrt(2) * (1 - mp.mpf(2) ** -n), eps, 700)


@settings(max_examples=40, deadline=None)
@given(k=st.integers(1, 5000), num=st.integers(-10 ** 6, 10 ** 6),
       eps=st.fractions(min_value=F(1, 10 ** 8), max_value=F(3, 2), max_denominator=10 ** 8))
def test_r2z_is_q2z_of_approx(k: int, num: int, eps: Fraction) -> None:
    """R2ZApprox rounds the very rational approx returns (computed in integers)."""
    r = rr.sqrt(k) * F(num, 997)
    assert r2z_approx(r, eps) == q2z_approx(approx(r, eps))


def test_small_integer_leaves_are_shared_and_exact() -> None:
    assert R.coerce(1000) is R.coerce(1000)
    assert R.coerce(-3).exact_value == -3
    big = 10 ** 30
    assert R.coerce(big) is not R.coerce(big)  # outside the shared range: a fresh leaf
    assert R.coerce(big).exact_value == big


@settings(max_examples=60, deadline=None)
@given(a=st.integers(0, 10 ** 12), b=st.integers(1, 10 ** 6))
def test_exact_square_roots(a: int, b: int) -> None:
    assert rr.sqrt(a * a).exact_value == a
    assert rr.sqrt(F(a * a, b * b)).exact_value == F(a, b)
    if a > 0:
        assert rr.sqrt(a * a + 1).exact_value is None  # never a square between a² and (a+1)²
        assert_within(approx(rr.sqrt(a * a + 1), F(1, 10 ** 20)),
                      lambda: mp.sqrt(mp.mpf(a * a + 1)), F(1, 10 ** 20), 200)


def test_building_outside_the_domain_defers_the_error() -> None:
    x = rr.sqrt(rr.pi - 4)  # the eager enclosure is NaN; no error until evaluated
    with pytest.raises(DomainError, match="sqrt"):
        approx(x, F(1, 10))
