"""roscert eval: certified decimals, JSON, and one-line errors with exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys

import flint
import mpmath
import pytest

from roscert.cli import main


def test_eval_digits_within_bound(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "exp(pi*sqrt(2011))", "--digits", "100"]) == 0
    out = capsys.readouterr().out.strip()
    with mpmath.workdps(400):
        ref = mpmath.exp(mpmath.pi * mpmath.sqrt(2011))
        assert abs(mpmath.mpf(out) - ref) <= mpmath.mpf(10) ** -100
    assert len(out.split(".")[1]) == 100


def test_eval_atan2_and_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "atan2(1,-1)", "--digits", "30", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["value"] == "2.356194490192344928846982537460"  # 3π/4 = 2.35…537459627…
    assert obj["digits"] == 30 and obj["error_bound"] == "1e-30"
    assert main(["eval", "--digits", "3", "--", "-1/3"]) == 0
    assert capsys.readouterr().out.strip() == "-0.333"
    assert main(["eval", "22/7", "--digits", "0"]) == 0
    assert capsys.readouterr().out.strip() == "3"
    assert main(["eval", "1/1000", "--digits", "2"]) == 0
    assert capsys.readouterr().out.strip() in ("0.00", "-0.00")


@pytest.mark.parametrize("argv,fragment", [
    (["eval", "sin(1"], "offset 5 | sin(1>>>"),
    (["eval", "2 $ 3"], "offset 2 | 2 >>>$ 3"),
    (["eval", "1/0"], "exact zero"),
    (["eval", "log(sqrt(2)-sqrt(2))"], "DomainError"),
    (["eval", "pi", "--digits", "100001"], "--digits must be between 0 and 100000"),
    (["eval", "pi", "--digits", "-1"], "--digits"),
])
def test_eval_errors_exit_2_one_line(argv: list[str], fragment: str,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1 and err.startswith("roscert: error:")


def test_eval_subprocess_many_digits() -> None:
    proc = subprocess.run([sys.executable, "-m", "roscert", "eval", "pi", "--digits", "20000"],
                          capture_output=True, text=True, timeout=60, check=True)
    out = proc.stdout.strip()
    assert out.startswith("3.14159265358979323846") and len(out) == 20002
    # Parsed by flint, not mpmath: without gmpy2, mpmath's str->int hits CPython's 4,300-digit limit.
    digits = flint.fmpz(out.replace(".", ""))
    ctx = flint.ctx
    old = ctx.prec
    ctx.prec = 67_000  # > 20,000 * log2(10) + margin
    try:
        err = abs(flint.arb(digits) / flint.arb(10) ** 20000 - flint.arb.pi())
        assert err < flint.arb(10) ** -20000
    finally:
        ctx.prec = old
