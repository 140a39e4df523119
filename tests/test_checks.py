"""roscert._checks: exact_rational and parse_rational (the one text → Fraction parser of user
input), and the CLI options that use it refusing a huge decimal exponent at once."""

from __future__ import annotations

import time
from fractions import Fraction as F

import pytest

from roscert._checks import MAX_DECIMAL_EXPONENT, exact_rational, parse_rational
from roscert.cli import main
from roscert.errors import InputError, SpecError


@pytest.mark.parametrize(("text", "value"), [
    ("3", F(3)), (" -1/2 ", F(-1, 2)), ("0.005", F(1, 200)), ("1e-3", F(1, 1000)),
    (f"1e{MAX_DECIMAL_EXPONENT}", F(10) ** MAX_DECIMAL_EXPONENT), ("2E-0001", F(2, 10)),
])
def test_parse_rational_is_exact(text: str, value: F) -> None:
    assert parse_rational(text, "f", "any") == value


@pytest.mark.parametrize(("text", "fragment"), [
    ("1/0", "not a rational"), ("nan", "not a rational"), ("1.2.3", "not a rational"),
    (f"1e{MAX_DECIMAL_EXPONENT + 1}", "exponent"), ("1e-99999999", "exponent"),
    ("1e1_0000", "exponent"),
])
def test_parse_rational_names_the_field(text: str, fragment: str) -> None:
    with pytest.raises(InputError, match=fragment) as info:
        parse_rational(text, "speed", "p/q")
    assert info.value.field == "speed" and "p/q" in str(info.value.allowed)


def test_exact_rational_refuses_floats_and_bools_with_the_callers_error() -> None:
    assert exact_rational(3, "x") == 3 and exact_rational(F(1, 3), "x") == F(1, 3)
    with pytest.raises(InputError, match="x"):
        exact_rational(0.5, "x")
    with pytest.raises(SpecError, match="flag"):
        exact_rational(True, "flag", SpecError)


@pytest.mark.parametrize("argv", [
    # Fraction("1e99999999") alone took over a minute before the exponent was checked
    ["certify", "icreate", "--target", "1e99999999,0"],
    ["run", "icreate", "--ros1", "--rate", "1e99999999"],
])
def test_cli_refuses_a_huge_exponent_at_once(capsys: pytest.CaptureFixture[str],
                                             argv: list[str]) -> None:
    t0 = time.perf_counter()
    assert main(argv) == 2
    assert time.perf_counter() - t0 < 5
    err = capsys.readouterr().err
    assert "exponent" in err and err.count("\n") == 1, err
