"""parse_expr: grammar, exactness, and errors pointing at the bad token."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import pytest
from reals_ref import assert_within

import roscert.reals as rr
from roscert.errors import DomainError, ParseError
from roscert.reals import approx, parse_expr

F = Fraction
EPS = F(1, 10 ** 40)


@pytest.mark.parametrize("text,value", [
    ("3/7", F(3, 7)), ("0.125", F(1, 8)), ("1.5e-3", F(3, 2000)), (".5", F(1, 2)),
    ("2^10", F(1024)), ("2**10", F(1024)), ("-2^2", F(-4)), ("2^-1", F(1, 2)),
    ("2^3^2", F(512)), ("(1+2)*3 - 4/2", F(7)), ("--3", F(3)), ("+4", F(4)),
    ("1 - 2 - 3", F(-4)), ("12/3/2", F(2)), ("sqrt(9/4)", F(3, 2)), ("min(1/3, 1/4)", F(1, 4)),
    ("max(1/3, -1)", F(1, 3)), ("abs(-7/2)", F(7, 2)), ("1e2", F(100)),
    # 6000 digits: beyond Python's 4300-digit int(str) limit
    ("123456789012345678901234567890" * 200,
     F(sum(123456789012345678901234567890 * 10 ** (30 * k) for k in range(200)))),
])
def test_exact_values(text: str, value: Fraction) -> None:
    x = parse_expr(text)
    assert x.is_exact and x.exact_value == value


@pytest.mark.parametrize("text,ref", [
    ("exp(pi*sqrt(2011))", lambda: mpmath.exp(mpmath.pi * mpmath.sqrt(2011))),
    ("atan2(1,-1)", lambda: 3 * mpmath.pi / 4),
    ("atan2(0, 0)", lambda: mpmath.pi / 2),
    ("atan2(0, -2)", lambda: mpmath.pi),
    ("arctanh(1/3) + arcsinh(2) + arcsin(1/2) + arccos(1/3) + arctan(5)",
     lambda: mpmath.atanh(mpmath.mpf(1) / 3) + mpmath.asinh(2) + mpmath.asin(0.5)
     + mpmath.acos(mpmath.mpf(1) / 3) + mpmath.atan(5)),
    ("ln(2) + log(3) + tanh(1) * cosh(2) - sinh(3) + tan(1) + e^pi",
     lambda: mpmath.log(2) + mpmath.log(3) + mpmath.tanh(1) * mpmath.cosh(2) - mpmath.sinh(3)
     + mpmath.tan(1) + mpmath.e ** mpmath.pi),
    ("2 ^ (1/3) + pi ** e", lambda: mpmath.cbrt(2) + mpmath.pi ** mpmath.e),
])
def test_real_values(text: str, ref: object) -> None:
    assert_within(approx(parse_expr(text), EPS), ref, EPS, 300)  # type: ignore[arg-type]


@pytest.mark.parametrize("text,position,fragment", [
    ("1 +", 3, "end of input"),
    ("sin(1", 5, "expected ')'"),
    ("foo(2)", 0, "unknown name 'foo'"),
    ("2 $ 3", 2, "unexpected character '$'"),
    ("atan2(1)", 7, "takes 2 arguments"),
    ("sin(1, 2)", 5, "takes 1 argument"),
    ("(1 + 2))", 7, "expected an operator"),
    ("pi(2)", 2, "constant"),
    ("sqrt 2", 5, "expected '('"),
    ("2 3", 2, "expected an operator"),
    ("", 0, "end of input"),
    ("1e999999", 0, "too large"),
    ("*3", 0, "expected a number"),
    ("1 + ()", 5, "expected a number"),
    ("١٢", 0, "unexpected character"),        # non-ASCII digits are not numbers (fmpz crashed)
    ("1١", 1, "unexpected character"),
])
def test_errors_point_at_the_bad_token(text: str, position: int, fragment: str) -> None:
    with pytest.raises(ParseError) as info:
        parse_expr(text)
    assert info.value.position == position
    assert fragment in str(info.value)
    assert "\n" not in str(info.value)


def test_nesting_limit_and_domain_errors() -> None:
    with pytest.raises(ParseError, match="nested deeper"):
        parse_expr("(" * 1000 + "1" + ")" * 1000)
    with pytest.raises(ParseError, match="unary"):
        parse_expr("-" * 1000 + "1")
    assert parse_expr("(" * 50 + "1" + ")" * 50).exact_value == 1
    with pytest.raises(DomainError, match="offset 1"):
        parse_expr("1/0")
    with pytest.raises(DomainError, match="offset 0"):
        parse_expr("sqrt(-1)")
    with pytest.raises(ParseError):
        parse_expr(3)  # type: ignore[arg-type]


def test_no_eval_anywhere() -> None:
    """Python syntax that is not in the grammar is rejected, not executed."""
    for text in ("__import__('os')", "[1]", "1 if 1 else 2", "lambda: 1", "x.y"):
        with pytest.raises(ParseError):
            parse_expr(text)
    assert rr.parse_expr("e").exact_value is None
