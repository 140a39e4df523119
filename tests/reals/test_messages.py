"""Numbers in error messages: exact when short, ten truncated significant digits when long."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

import roscert.reals as rr
from roscert.errors import DomainError
from roscert.reals._real import _q_text


@given(st.integers(min_value=-(1 << 3000), max_value=1 << 3000).filter(bool),
       st.integers(min_value=1, max_value=1 << 3000))
@example(num=-(10 ** 500), den=3)
@example(num=10 ** 49 + 1, den=10 ** 60)
@example(num=3 ** 300, den=3 ** 290 + 1)
def test_long_rationals_shown_by_ten_truncated_digits(num: int, den: int) -> None:
    q = Fraction(num, den)
    text = _q_text(q)
    if max(abs(q.numerator).bit_length(), q.denominator.bit_length()) <= 160:
        assert text == str(q)
        return
    mantissa, rest = text.split(" ", 1)
    assert rest.startswith("(a rational of ") and len(text) < 60
    head, exp = mantissa.split("e")
    digits = head.lstrip("-").replace(".", "")
    assert len(digits) == 10 and digits[0] != "0" and head.startswith("-") == (q < 0)
    m, e = int(digits), int(exp)
    scale = Fraction(10) ** (e - 9)
    assert m * scale <= abs(q) < (m + 1) * scale  # truncated toward zero, 10 significant digits


def test_domain_error_names_a_huge_argument_in_one_short_line() -> None:
    with pytest.raises(DomainError) as info:
        rr.sqrt(-(Fraction(10) ** 500))
    msg = str(info.value)
    assert "-1.000000000e+500" in msg and len(msg) < 200
