"""Text for people: escaping for XML/HTML and short, honest renderings of numbers and payloads.

Nothing here computes a bound. A proved interval ``[lo, hi]`` with rational ends is shown as a
decimal interval rounded *outward* (``lo`` down, ``hi`` up), so the printed interval always
contains the proved one; the exact rationals stay in the certificate JSON.
"""

from __future__ import annotations

import dataclasses
import html
import re
from collections.abc import Mapping
from decimal import Decimal
from fractions import Fraction
from typing import Any

# XML 1.0 forbids these code points even when escaped; a payload string carrying one would make
# the SVG unparsable, so they are replaced by U+FFFD before escaping.
_XML_INVALID = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff\ud800-\udfff]")


def clean_text(text: str) -> str:
    """``text`` with the characters XML 1.0 cannot carry replaced by U+FFFD."""
    return _XML_INVALID.sub("\ufffd", text)


def esc(value: object) -> str:
    """HTML/XML-escape ``str(value)`` for element text and double- or single-quoted attributes."""
    return html.escape(clean_text(str(value)), quote=True)


def to_exact(value: object, field: str) -> Fraction | None:
    """``value`` as a ``Fraction`` when it is exact (``int``, ``Fraction``, or a string such as
    ``"7071/500"`` or ``"-0.25"`` as certificates carry them); ``None`` for a float."""
    from roscert._checks import parse_rational
    from roscert.errors import InputError

    if isinstance(value, bool):
        raise InputError(f"{field} must be a number, got {value!r}", field=field,
                         allowed="int, Fraction, float, or a rational string 'p/q'")
    if isinstance(value, (int, Fraction)):
        return Fraction(value)
    if isinstance(value, Decimal):
        return Fraction(value)
    if isinstance(value, float):
        return None
    if isinstance(value, str):
        # parse_rational refuses a huge decimal exponent before Fraction() would evaluate it
        return parse_rational(value, field, "int, Fraction, float, or a rational string 'p/q'")
    raise InputError(f"{field} must be a number, got {value!r}", field=field,
                     allowed="int, Fraction, float, or a rational string 'p/q'")


def _floor_log10(q: Fraction) -> int:
    """The integer ``e`` with ``10**e <= q < 10**(e+1)`` for ``q > 0``, found exactly."""
    e = len(str(q.numerator)) - len(str(q.denominator))
    while Fraction(10) ** e > q:
        e -= 1
    while Fraction(10) ** (e + 1) <= q:
        e += 1
    return e


def _decimal_str(n: int, k: int) -> str:
    """The decimal text of ``n / 10**k`` (exact)."""
    if k <= 0:
        return str(n * 10 ** (-k))
    sign = "-" if n < 0 else ""
    s = str(abs(n)).rjust(k + 1, "0")
    whole, frac = s[:-k], s[-k:].rstrip("0")
    return f"{sign}{whole}.{frac}" if frac else f"{sign}{whole}"


def fmt_directed(q: Fraction, direction: str, digits: int = 6) -> str:
    """``q`` rounded to ``digits`` significant decimal digits toward ``-inf`` (``"down"``) or
    ``+inf`` (``"up"``), exactly; the result equals ``q`` when ``q`` needs no more digits.
    Very small or large magnitudes come out in e-notation (``6.66667e-13``)."""
    if q == 0:
        return "0"
    k = digits - 1 - _floor_log10(abs(q))
    scaled = q * Fraction(10) ** k
    n = scaled.__floor__() if direction == "down" else scaled.__ceil__()
    # Decimal's "g" keeps every digit and switches to e-notation only for tiny or huge values
    return format(Decimal(_decimal_str(n, k)), "g")


def fmt_exact(q: Fraction) -> str:
    """The exact rational as ``p`` or ``p/q``."""
    return str(q.numerator) if q.denominator == 1 else f"{q.numerator}/{q.denominator}"


def fmt_number(value: object, digits: int = 6) -> str:
    """A short rendering of one number: integers and small rationals exactly (``7071/500``),
    other rationals as ``≈`` a nearest decimal, floats with ``digits`` significant digits."""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    if isinstance(value, (int, Fraction)):
        q = Fraction(value)
        exact = fmt_exact(q)
        if len(exact) <= 12:
            return exact
        near = fmt_directed(q, "down", digits)
        up = fmt_directed(q, "up", digits)
        # pick the nearer of the two directed roundings; "≈" says it is not the exact value
        closer = near if q - Fraction(near) <= Fraction(up) - q else up
        return f"≈{closer}"
    return str(value)


def fmt_interval(lo: object, hi: object, digits: int = 6) -> str:
    """``[lo, hi]``: exact ends rounded outward, float ends with ``digits`` significant digits."""
    qlo, qhi = to_exact(lo, "lo"), to_exact(hi, "hi")
    slo = fmt_directed(qlo, "down", digits) if qlo is not None else f"{lo:.{digits}g}"
    shi = fmt_directed(qhi, "up", digits) if qhi is not None else f"{hi:.{digits}g}"
    return f"[{slo}, {shi}]"


def fmt_value(value: Any, max_len: int = 60) -> str:
    """A readable, length-limited rendering of a parameter or payload value: numbers via
    :func:`fmt_number`, dataclasses (e.g. ``Polar2D``) as ``(rad=…, theta=…)``, sequences and
    mappings element-wise; longer text is cut with ``…``."""
    return abbreviate(_render(value, depth=0), max_len)


def abbreviate(text: str, max_len: int) -> str:
    """``text`` cut to at most ``max_len`` characters, ending in ``…`` when cut."""
    if max_len < 1:
        return ""
    return text if len(text) <= max_len else text[: max_len - 1] + "…"


def _render(value: Any, depth: int) -> str:
    if depth > 4:
        return "…"
    if isinstance(value, (bool, int, float, Fraction)):
        return fmt_number(value)
    if isinstance(value, str):
        return value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        inner = ", ".join(f"{f.name}={_render(getattr(value, f.name), depth + 1)}"
                          for f in dataclasses.fields(value))
        return f"({inner})"
    if isinstance(value, Mapping):
        inner = ", ".join(f"{k}: {_render(v, depth + 1)}" for k, v in value.items())
        return "{" + inner + "}"
    if isinstance(value, (list, tuple)):
        inner = ", ".join(_render(v, depth + 1) for v in value)
        return f"[{inner}]" if isinstance(value, list) else f"({inner})"
    return str(value)
