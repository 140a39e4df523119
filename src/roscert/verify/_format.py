"""Plain-text forms of exact numbers for certificates (not part of the kernel: a formatting bug
cannot make a proved box wrong, only its printed copy, which the JSON's exact fields double)."""

from __future__ import annotations

from fractions import Fraction

from roscert.agents import QInterval

__all__ = ["interval_json", "q_str"]


def q_str(q: Fraction | int) -> str:
    """An exact rational as ``"p/q"`` (``"p"`` for integers)."""
    q = Fraction(q)
    return str(q.numerator) if q.denominator == 1 else f"{q.numerator}/{q.denominator}"


def _decimal(q: Fraction, digits: int, up: bool) -> str:
    scale = 10**digits
    n = (q * scale).__ceil__() if up else (q * scale).__floor__()
    sign = "-" if n < 0 else ""
    n = abs(n)
    whole, frac = divmod(n, scale)
    return f"{sign}{whole}.{frac:0{digits}d}" if digits else f"{sign}{whole}"


def interval_json(iv: QInterval, digits: int = 9) -> list[str]:
    """``[lo, hi]`` as decimal strings with ``digits`` decimals, rounded outward (the printed
    interval contains the exact one)."""
    return [_decimal(iv.lo, digits, up=False), _decimal(iv.hi, digits, up=True)]
