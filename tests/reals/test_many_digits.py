"""The Many Digits competition problems at 100 digits against mpmath at 200 digits."""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from typing import Any

import mpmath
import pytest
from reals_ref import mpq

import roscert.reals as rr
from roscert.cli._eval import format_decimal
from roscert.reals import approx

mp = mpmath

PROBLEMS: list[tuple[str, str, Callable[[], rr.Real], Callable[[], Any]]] = [
    ("C01", "sin(tan(cos(1)))", lambda: rr.sin(rr.tan(rr.cos(1))),
     lambda: mp.sin(mp.tan(mp.cos(1)))),
    ("C02", "sqrt(e/pi)", lambda: rr.sqrt(rr.e / rr.pi), lambda: mp.sqrt(mp.e / mp.pi)),
    ("C03", "sin((e+1)^3)", lambda: rr.sin((rr.e + 1) ** 3), lambda: mp.sin((mp.e + 1) ** 3)),
    ("C04", "exp(pi*sqrt(2011))", lambda: rr.exp(rr.pi * rr.sqrt(2011)),
     lambda: mp.exp(mp.pi * mp.sqrt(2011))),
    ("C05", "exp(exp(exp(1/2)))", lambda: rr.exp(rr.exp(rr.exp(Fraction(1, 2)))),
     lambda: mp.exp(mp.exp(mp.exp(mp.mpf(1) / 2)))),
    ("C06", "arctanh(1-arctanh(1-arctanh(1-arctanh(1/pi))))",
     lambda: rr.atanh(1 - rr.atanh(1 - rr.atanh(1 - rr.atanh(1 / rr.pi)))),
     lambda: mp.atanh(1 - mp.atanh(1 - mp.atanh(1 - mp.atanh(1 / mp.pi))))),
    ("C07", "pi^1000", lambda: rr.pi ** 1000, lambda: mp.pi ** 1000),
    ("C11", "tan(sqrt(2))+arctanh(sin(1))", lambda: rr.tan(rr.sqrt(2)) + rr.atanh(rr.sin(1)),
     lambda: mp.tan(mp.sqrt(2)) + mp.atanh(mp.sin(1))),
    ("C12", "arcsin(1/e^2)+arcsinh(e^2)", lambda: rr.asin(1 / rr.e ** 2) + rr.asinh(rr.e ** 2),
     lambda: mp.asin(1 / mp.e ** 2) + mp.asinh(mp.e ** 2)),
]


@pytest.mark.parametrize("name,text,build,ref", PROBLEMS, ids=[p[0] for p in PROBLEMS])
def test_many_digits_100(name: str, text: str, build: Callable[[], rr.Real],
                         ref: Callable[[], Any]) -> None:
    eps = Fraction(1, 10 ** 100)
    # 200 significant digits are not enough for π^1000 ≈ 10^497: use 200 digits after the point
    with mp.workdps(200 + 600):
        exact = +ref()
        q = approx(build(), eps)
        assert abs(mpq(q) - exact) <= mpq(eps)
        # the parser builds the same real
        assert abs(mpq(approx(rr.parse_expr(text), eps)) - exact) <= mpq(eps)
        # the CLI's decimal is within 10^-100
        dec = format_decimal(build(), 100)
        assert abs(mp.mpf(dec) - exact) <= mp.mpf(10) ** -100
        assert len(dec.split(".")[1]) == 100
