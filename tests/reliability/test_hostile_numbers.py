"""One number reader with hard limits on every surface (issue 15): ASCII digits only (Unicode
digits such as '٩' once got past the exponent guard and hung every rational input), bounded
exponents and digit counts, nothing too long to print; ``eval`` enforces its depth and bit
ceilings on every operation, powers included; argparse no longer misreads values that start
with a minus sign. Every case runs the real command and must answer in one line, quickly."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from fractions import Fraction
from pathlib import Path

import pytest

from roscert._checks import MAX_RATIONAL_DIGITS, echo, format_rational, parse_rational
from roscert.errors import InputError

UNICODE_EXPONENT = "1e-٩٩٩٩٩٩"


def _cli(*argv: str, timeout: float = 60) -> tuple[int, str, str, float]:
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "roscert", *argv], capture_output=True,
                       text=True, timeout=timeout)
    return r.returncode, r.stdout, r.stderr, time.monotonic() - t0


def _one_error(code: int, out: str, err: str, limit: int = 600) -> None:
    assert code == 2 and out == "", (code, out, err)
    assert len(err.splitlines()) == 1 and err.startswith("roscert: error: ") and \
        len(err) < limit, err
    assert "Traceback" not in err


@pytest.mark.parametrize("text", [UNICODE_EXPONENT, "١٢", "1e٣", "٠.٥", "1_000", "1/٣", "nan",
                                  "inf", "-inf", "Infinity", "1e1001", "1e-1001", "0x10", "1//2",
                                  "1/-2", "--1", "1e", ".", "", " ", "9" * (MAX_RATIONAL_DIGITS + 1),
                                  "1/" + "9" * (MAX_RATIONAL_DIGITS + 1), "1" * 3999 + "e10",
                                  "1e-" + "9" * 10**5, "1" * 10**6])
def test_parse_rational_refuses_at_once(text: str) -> None:
    t0 = time.perf_counter()
    with pytest.raises(InputError) as info:
        parse_rational(text, "x", "a rational")
    assert time.perf_counter() - t0 < 1.0
    assert len(str(info.value)) < 400 and "\n" not in str(info.value)


@pytest.mark.parametrize("text,value", [("1", 1), ("-3/4", Fraction(-3, 4)), (" 0.005 ", Fraction(1, 200)),
                                        ("1e-3", Fraction(1, 1000)), ("1.5E+2", 150), (".5", Fraction(1, 2)),
                                        ("5.", 5), ("+2", 2), ("0" * 5000 + "7", 7),
                                        ("1e1000", 10**1000)])
def test_parse_rational_reads_ascii_rationals_exactly(text: str, value: Fraction) -> None:
    assert parse_rational(text, "x", "a rational") == value


def test_long_numbers_print_as_leading_digits_and_size() -> None:
    big = Fraction(10**5000 + 1, 3)
    s = format_rational(big)
    assert s.startswith("100000000000…/3") and "5001-digit numerator" in s and len(s) < 100
    assert format_rational(Fraction(-1, 3)) == "-1/3"
    assert echo(10**5000).endswith("(≈ 5001 digits)")  # repr() of it raises ValueError
    assert "too long" in echo([10**5000])


@pytest.mark.parametrize("argv", [
    ["certify", "icreate", "--target", f"{UNICODE_EXPONENT},1"],
    ["certify", "icreate", "--target", "-inf,1"],
    ["certify", "icreate", "--target", "1,nan"],
    ["certify", "icreate", "--region", "0,1,0,1", "--min-radius", UNICODE_EXPONENT],
    ["eval", UNICODE_EXPONENT],
    ["eval", "2^2^2^2^2^2"],
    ["eval", "2^(2^40)"],
    ["eval", "16^6e9"],
    ["eval", "2^(10^8)"],
    ["eval", "(1/2)^(-(2^40))"],
    ["eval", "(2^4000000)*(2^4000000)"],
    ["eval", "exp(10^7)"],
    ["eval", "2^" * 1000 + "1"],
    ["eval", "(" * 1000 + "1" + ")" * 1000],
    ["eval", "-" * 1000 + "1"],
    ["eval", "1+" * 60000 + "x"],  # 120 KB: the error is not echoed whole
])
def test_cli_numbers_are_one_clear_line(argv: list[str]) -> None:
    code, out, err, took = _cli(*argv)
    _one_error(code, out, err)
    assert took < 30, took  # no hang (16^6e9 once reached 15.7 GB)


def test_a_params_file_with_long_or_unicode_numbers(tmp_path: Path) -> None:
    code, toml, _, _ = _cli("params", "icreate")
    assert code == 0
    for value in ('"1/' + "9" * 4400 + '"', "9" * 5000, f'"{UNICODE_EXPONENT}"',
                  '"1/' + "7" * 3999 + '"'):
        lines = [f"rotspeed = {value}" if ln.startswith("rotspeed =") else
                 f"delay = {value}" if ln.startswith("delay =") and "7" in value else ln
                 for ln in toml.splitlines()]
        p = tmp_path / "p.toml"
        p.write_text("\n".join(lines))
        code, out, err, took = _cli("certify", "icreate", "--target", "1,1", "--params", str(p))
        assert code in (0, 2), err
        if code == 2:
            _one_error(code, out, err)
        assert took < 60


def test_deep_toml_is_one_line(tmp_path: Path) -> None:
    p = tmp_path / "deep.toml"
    p.write_text("a = " + "[" * 100_000 + "]" * 100_000 + "\n")
    for robot in ("icreate", "train"):
        argv = ["certify", robot, "--params", str(p)]
        if robot == "icreate":
            argv[2:2] = ["--target", "1,1"]
        _one_error(*_cli(*argv)[:3])


def test_eval_reads_values_starting_with_a_minus_sign() -> None:
    assert _cli("eval", "--1", "-d", "2")[:2] == (0, "1.00\n")
    assert _cli("eval", "-pi", "--digits", "3")[:2] == (0, "-3.142\n")
    assert _cli("eval", "--dig", "1", "-e")[:2] == (0, "-2.7\n")  # abbreviations still options
    code, out, _, _ = _cli("eval", "2^(2^20)", "-d", "0")  # inside the ceiling: computed
    assert code == 0 and len(out) > 300_000


def test_check_cert_refuses_json_numbers_out_of_range(tmp_path: Path) -> None:
    for raw in ('{"schema": 1e999999}', '{"schema": -1e999999}', '{"schema": 1e-999999}',
                '{"schema": NaN}', '{"schema": Infinity}', '{"a": 1, "a": 2}',
                '{"schema": ' + "9" * 5000 + "}", "[" * 100_000 + "]" * 100_000,
                # parsed by Python's reader, but deeper than any certificate (a child process
                # re-reading it near the interpreter's limit once printed a traceback)
                '{"schema": ' + "[" * 900 + "]" * 900 + "}"):
        p = tmp_path / "c.json"
        p.write_text(raw)
        code, out, err, _ = _cli("check-cert", str(p))
        _one_error(code, out, err)
    json.loads('{"schema": 1e999999}')  # what Python's reader alone would take (inf)
