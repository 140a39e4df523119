from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from roscert.errors import InputError
from roscert.geometry import Polar2D
from roscert.report import Interval, normalize_label
from roscert.report._format import (
    abbreviate,
    esc,
    fmt_directed,
    fmt_interval,
    fmt_number,
    fmt_value,
)

F = Fraction


def test_directed_rounding_examples() -> None:
    assert fmt_directed(F(1, 3), "down") == "0.333333"
    assert fmt_directed(F(1, 3), "up") == "0.333334"
    assert fmt_directed(F(-1, 3), "down") == "-0.333334"
    assert fmt_directed(F(-1, 3), "up") == "-0.333333"
    assert fmt_directed(F(7071, 500), "down") == "14.142"
    assert fmt_directed(F(123456789), "down", 3) == "123000000"
    assert fmt_directed(F(0), "up") == "0"
    assert fmt_interval(F(69, 50), F(29, 20)) == "[1.38, 1.45]"
    assert fmt_interval(0.1, 0.25) == "[0.1, 0.25]"


@given(st.fractions(), st.integers(min_value=1, max_value=12))
def test_directed_rounding_encloses_the_exact_value(q: Fraction, digits: int) -> None:
    assert Fraction(fmt_directed(q, "down", digits)) <= q <= Fraction(fmt_directed(q, "up", digits))


def test_numbers_and_values_are_rendered_briefly() -> None:
    assert fmt_number(F(7071, 500)) == "7071/500"
    assert fmt_number(F(1, 3) + F(10**12)) == "≈1000000000000"
    assert fmt_number(F(2, 3 * 10**12)) == "≈6.66667e-13"
    assert fmt_directed(F(2, 3 * 10**12), "up") == "6.66667e-13"
    assert fmt_number(0.1) == "0.1"
    assert fmt_value(Polar2D(F(0), F(-1, 2))) == "(rad=0, theta=-1/2)"
    assert fmt_value({"a": [1, (2, 3)]}) == "{a: [1, (2, 3)]}"
    assert fmt_value("x" * 100, 10) == "x" * 9 + "…"
    assert abbreviate("abc", 3) == "abc"


def test_escaping_covers_markup_quotes_and_xml_invalid_characters() -> None:
    assert esc("<a href=\"x\">'&") == "&lt;a href=&quot;x&quot;&gt;&#x27;&amp;"
    assert esc("bell\x07") == "bell\ufffd"


def test_labels_and_intervals_validate() -> None:
    assert normalize_label("Proved") == "proved"

    class L:
        value = "tested"

    assert normalize_label(L()) == "tested"
    with pytest.raises(InputError, match="allowed: one of proved"):
        normalize_label("sure")
    with pytest.raises(InputError, match="lo <= hi"):
        Interval(2, 1)
    with pytest.raises(InputError, match="finite"):
        Interval(0.0, float("inf"))
    assert Interval.of(["1/3", "1/2"]) == Interval(F(1, 3), F(1, 2))
    with pytest.raises(InputError, match=r"\[lo, hi\]"):
        Interval.of([1, 2, 3])
    assert not Interval(0, 0.5).is_exact
