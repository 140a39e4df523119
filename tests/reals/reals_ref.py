"""mpmath references for the reals tests (computed at a much higher precision than asked)."""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from typing import Any

import mpmath


def mp_value(fn: Callable[[], Any], prec_bits: int) -> Any:
    """Evaluate ``fn`` (an mpmath expression) at ``prec_bits`` bits."""
    with mpmath.workprec(prec_bits):
        return +fn()


def mpq(q: Fraction) -> Any:
    """An mpf for the rational ``q`` at the current mpmath precision (rounded once)."""
    return mpmath.mpf(q.numerator) / q.denominator


def assert_within(q: Fraction, ref_fn: Callable[[], Any], eps: Fraction, bits: int) -> None:
    """``|q − ref| ≤ eps`` with the reference at 2×``bits`` + 64 bits (its own error is far below
    eps, so a small slack of eps/2^40 covers it)."""
    prec = 2 * bits + 64
    with mpmath.workprec(prec):
        ref = +ref_fn()
        err = abs(mpq(q) - ref)
        bound = mpq(eps) * (1 + mpmath.mpf(2) ** -40)
        assert err <= bound, f"|{q} - {ref}| = {err} > eps = {mpq(eps)}"


def eps_bits(eps: Fraction) -> int:
    """Roughly log2(1/eps), at least 64."""
    return max(64, eps.denominator.bit_length() - eps.numerator.bit_length() + 2)
