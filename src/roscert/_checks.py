"""Argument checks shared by the packages above ``roscert.reals`` (which imports nothing of
roscert's): each raises the :class:`~roscert.errors.RoscertError` subclass its caller names,
with the bad field and the allowed range. :func:`exact_rational`, the one check the kernel
relies on, lives in :mod:`roscert._exact` (trusted) and is re-exported here."""

from __future__ import annotations

import re
from fractions import Fraction
from typing import Any

from roscert._exact import exact_rational as exact_rational  # re-exported
from roscert.errors import InputError

MAX_DECIMAL_EXPONENT = 1000
"""Largest accepted ``|e|`` in a decimal such as ``"1e-3"``: ``Fraction("1e99999999")`` computes
``10**99999999`` (minutes of CPU) before any range check could refuse it."""

MAX_RATIONAL_DIGITS = 4000
"""Most decimal digits a rational read from text may have in its numerator or denominator
(after a decimal exponent is applied): below Python's 4,300-digit ``int``/``str`` conversion
limit, so every accepted number can be printed and hashed again."""

#: ASCII only: ``str.isdigit`` and ``Fraction()`` also take "٩" (Arabic-Indic) and "_"
_RATIONAL = re.compile(r"(?P<sign>[+-]?)(?:(?P<num>[0-9]+)/(?P<den>[0-9]+)"
                       r"|(?P<whole>[0-9]*)(?:\.(?P<frac>[0-9]*))?(?:[eE](?P<exp>[+-]?[0-9]+))?)",
                       re.ASCII)
_BLANKS = " \t\r\n"
_ECHO = 60


def echo(text: Any, limit: int = _ECHO) -> str:
    """``repr(text)`` for an error message, cut to about ``limit`` characters with the full
    length said (a 130 KB expression or a 4,300-digit number is not echoed whole)."""
    if isinstance(text, str) and len(text) > limit:
        return f"{text[:limit]!r}… ({len(text)} characters)"
    if isinstance(text, (int, Fraction)) and not isinstance(text, bool):
        return format_rational(text, limit)  # repr() of a 4,300-digit int raises
    try:
        s = repr(text)
    except ValueError:  # a 4,300-digit int inside a list
        return f"a {type(text).__name__} holding a number too long to print"
    return s if len(s) <= limit + 20 else f"{s[:limit]}… ({len(s)} characters)"


def format_rational(q: Fraction | int, limit: int = 40) -> str:
    """``q`` as ``"p/q"`` (or ``"p"``) if that is at most ``limit`` characters, else its leading
    digits and its size, e.g. ``"1234567…/9… (a 5000-digit numerator over a 3-digit
    denominator)"``: never a ``str()`` of an unbounded integer (Python refuses 4,300+ digits)."""
    q = Fraction(q)
    n, d = q.numerator, q.denominator
    if n.bit_length() <= 128 and d.bit_length() <= 128:
        s = str(n) if d == 1 else f"{n}/{d}"
        if len(s) <= limit:
            return s
    return f"{_lead(n)}/{_lead(d)} (≈ {_digits(n)}-digit numerator, {_digits(d)}-digit " \
           f"denominator)" if d != 1 else f"{_lead(n)} (≈ {_digits(n)} digits)"


def _digits(n: int) -> int:
    """Decimal digits of ``|n|``, exact up to one (from its bit length: no conversion)."""
    return max(1, int(abs(n).bit_length() * 0.30102999566398120) + 1)


def _lead(n: int, k: int = 12) -> str:
    """The first ``k`` significant digits of ``n`` followed by ``…`` when there are more."""
    m = abs(n)
    extra = _digits(m) - k - 1
    if extra > 0:
        m //= 10 ** extra
    s = str(m)
    sign = "-" if n < 0 else ""
    return sign + (s[:k] + "…" if extra > 0 or len(s) > k else s)


def parse_rational(text: str, name: str, allowed: str) -> Fraction:
    """``text`` — an integer, ``"p/q"`` or a decimal such as ``"0.005"`` or ``"1e-3"`` (ASCII
    digits only, surrounding blanks ignored) — as an exact :class:`~fractions.Fraction`;
    otherwise an :class:`~roscert.errors.InputError` naming the field ``name`` with the
    ``allowed`` forms. The one reader of rationals from text: a decimal exponent beyond
    ±:data:`MAX_DECIMAL_EXPONENT` or more than :data:`MAX_RATIONAL_DIGITS` digits is refused
    before anything is evaluated, so no input takes long to read or cannot be printed."""
    rule = (f"{allowed}; ASCII digits, |exponent| <= {MAX_DECIMAL_EXPONENT}, at most "
            f"{MAX_RATIONAL_DIGITS} digits")
    if not isinstance(text, str):
        raise InputError(f"{name} = {echo(text)} is not a rational number", field=name,
                         allowed=rule)
    s = text.strip(_BLANKS)
    m = _RATIONAL.fullmatch(s) if len(s) <= 3 * MAX_RATIONAL_DIGITS else None
    if m is None or (m["num"] is None and not (m["whole"] or m["frac"])):
        raise InputError(f"{name} = {echo(text)} is not a rational number", field=name,
                         allowed=rule)
    sign = -1 if m["sign"] == "-" else 1
    if m["num"] is not None:
        num, den = m["num"].lstrip("0"), m["den"].lstrip("0")
        if max(len(num), len(den)) > MAX_RATIONAL_DIGITS:
            raise InputError(f"{name} = {echo(text)}: more than {MAX_RATIONAL_DIGITS} digits",
                             field=name, allowed=rule)
        if not den:
            raise InputError(f"{name} = {echo(text)} is not a rational number (denominator 0)",
                             field=name, allowed=rule)
        return Fraction(sign * int(num or "0"), int(den))
    whole, frac, exp = m["whole"] or "", m["frac"] or "", m["exp"]
    e = exp.lstrip("+-").lstrip("0") if exp is not None else ""
    if len(e) > 4 or (e and int(e) > MAX_DECIMAL_EXPONENT):
        raise InputError(f"{name} = {echo(text)}: decimal exponent beyond "
                         f"±{MAX_DECIMAL_EXPONENT}", field=name, allowed=rule)
    k = (-int(e) if exp is not None and exp.startswith("-") else int(e or "0")) - len(frac)
    digits = (whole + frac).lstrip("0")
    if len(digits) + max(k, 0) > MAX_RATIONAL_DIGITS or max(-k, 0) > MAX_RATIONAL_DIGITS:
        raise InputError(f"{name} = {echo(text)}: more than {MAX_RATIONAL_DIGITS} digits",
                         field=name, allowed=rule)
    value = sign * int(digits or "0")
    return Fraction(value * 10 ** k) if k >= 0 else Fraction(value, 10 ** -k)
