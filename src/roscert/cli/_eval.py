"""``roscert eval EXPR --digits N``: a certified decimal value of a real expression.

The printed decimal has ``N`` digits after the point and differs from the exact value by at most
``10^-N``: a rational within ``10^-N·2^-16`` (:func:`roscert.reals.approx`) is rounded to the
nearest multiple of ``10^-N``, so the digits are the correctly rounded ones unless the value lies
within ``10^-N·2^-16`` of a rounding tie.
"""

from __future__ import annotations

import argparse
import json
import sys
from fractions import Fraction
from typing import Any

from roscert.errors import InputError

#: Largest accepted ``--digits``; beyond it evaluation takes minutes and the output megabytes.
MAX_DIGITS = 100_000


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "eval", help="evaluate a real expression to N certified decimal digits",
        description="Evaluate EXPR (numbers, + - * / ^ **, pi, e, sqrt, exp, log, sin, cos, tan, "
                    "atan, atan2, asin, acos, sinh, cosh, tanh, asinh, atanh, abs, min, max) and "
                    f"print it with N digits after the point, error ≤ 10^-N (N ≤ {MAX_DIGITS}). "
                    "atan2(y, x) is ROSCoq's polar angle in [-pi, pi]: atan2(0, 0) = pi/2, "
                    "atan2(0, x<0) = pi. Angles are in radians.")
    p.add_argument("expr", metavar="EXPR", help='e.g. "exp(pi*sqrt(2011))" or "-pi/2"')
    p.add_argument("--digits", "-d", type=int, default=30, metavar="N",
                   help=f"digits after the decimal point, 0..{MAX_DIGITS} (default 30)")
    p.add_argument("--json", action="store_true", help="print a JSON object instead")
    # an expression may start with a minus sign ("-pi", "--1"): anything that is not one of the
    # options above (nor an abbreviation of one) is the expression
    from roscert.cli._icreate import allow_negative_values

    allow_negative_values(p, r"^-.")
    p.set_defaults(func=run)


def format_decimal(x: Any, digits: int) -> str:
    """``x`` (a :class:`~roscert.reals.Real`) as a decimal string with ``digits`` digits after
    the point, within ``10^-digits`` of the exact value."""
    from flint import fmpz

    from roscert.reals import approx

    scale = 10 ** digits
    q = approx(x, Fraction(1, scale << 16))
    num = q.numerator * scale
    den = q.denominator
    n = (2 * num + den) // (2 * den)  # nearest integer to q·10^N: at most 10^-N/2 more
    sign = "-" if n < 0 else ""
    s = str(fmpz(abs(n)))  # fmpz: no 4300-digit str() limit
    if digits == 0:
        return sign + s
    s = s.rjust(digits + 1, "0")
    return f"{sign}{s[:-digits]}.{s[-digits:]}"


def _located(exc: Any, expr: str, context: int = 30) -> str:
    """The error and where it is: at most ``context`` characters of the expression on each side
    of ``>>>`` (a 130 KB expression is not echoed whole)."""
    pos = getattr(exc, "position", None)
    if pos is None:
        return str(exc)
    before = expr[max(0, pos - context):pos]
    after = expr[pos:pos + context]
    return (f"{exc} | {'…' if pos > context else ''}{before}>>>{after}"
            f"{'…' if len(expr) > pos + context else ''}")


def run(args: argparse.Namespace) -> int:
    from roscert.errors import DomainError, ParseError, PrecisionError
    from roscert.reals import parse_expr

    digits = args.digits
    if not 0 <= digits <= MAX_DIGITS:
        raise InputError(f"--digits must be between 0 and {MAX_DIGITS}, got {digits}",
                         field="--digits", allowed=f"0..{MAX_DIGITS}")
    expr = args.expr
    try:
        value = parse_expr(expr)
        text = format_decimal(value, digits)
    except ParseError as exc:
        raise InputError(_located(exc, expr), field="expression") from None
    except (DomainError, PrecisionError) as exc:
        raise InputError(f"{type(exc).__name__}: {exc}", field="expression") from None
    if args.json:
        out = {"expression": expr, "digits": digits, "value": text,
               "error_bound": f"1e-{digits}", "guarantee": "|value - exact| <= error_bound"}
        sys.stdout.write(json.dumps(out) + "\n")
    else:
        sys.stdout.write(text + "\n")
    return 0
