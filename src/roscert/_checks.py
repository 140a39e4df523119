"""Argument checks shared by the packages above ``roscert.reals`` (which imports nothing of
roscert's): each raises the :class:`~roscert.errors.RoscertError` subclass its caller names,
with the bad field and the allowed range.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

import re
from fractions import Fraction
from typing import Any

from roscert.errors import InputError, RoscertError


def exact_rational(value: Any, name: str, error: type[RoscertError] = InputError) -> Fraction:
    """``value`` as a :class:`~fractions.Fraction` if it is exact — an ``int`` or a ``Fraction``,
    not a ``bool`` and never a float (floats would enter exact claims); otherwise ``error``
    naming the field ``name``. A ``Fraction`` is returned as is (no copy: hot paths and identity
    caches rely on it)."""
    if type(value) is Fraction:
        return value
    if isinstance(value, bool) or not isinstance(value, (int, Fraction)):
        raise error(f"{name} must be an exact rational (int or Fraction), got {value!r}",
                    field=name, allowed="int or fractions.Fraction")
    return Fraction(value)


MAX_DECIMAL_EXPONENT = 1000
"""Largest accepted ``|e|`` in a decimal such as ``"1e-3"``: ``Fraction("1e99999999")`` computes
``10**99999999`` (minutes of CPU) before any range check could refuse it."""

_EXPONENT = re.compile(r"[eE][+-]?([0-9_]+)$")


def parse_rational(text: str, name: str, allowed: str) -> Fraction:
    """``text`` — an integer, ``"p/q"`` or a decimal such as ``"0.005"`` or ``"1e-3"`` (surrounding
    blanks ignored) — as an exact :class:`~fractions.Fraction`; otherwise an
    :class:`~roscert.errors.InputError` naming the field ``name`` with the ``allowed`` forms. A
    decimal exponent beyond ±:data:`MAX_DECIMAL_EXPONENT` is refused before it is evaluated."""
    stripped = text.strip()
    exp = _EXPONENT.search(stripped)
    digits = exp.group(1).replace("_", "").lstrip("0") if exp is not None else ""
    if len(digits) > 4 or (digits and int(digits) > MAX_DECIMAL_EXPONENT):
        raise InputError(f"{name} = {text!r}: decimal exponent beyond ±{MAX_DECIMAL_EXPONENT}",
                         field=name,
                         allowed=f"{allowed}; |exponent| <= {MAX_DECIMAL_EXPONENT}")
    try:
        return Fraction(stripped)
    except (ValueError, ZeroDivisionError):
        raise InputError(f"{name} = {text!r} is not a rational number", field=name,
                         allowed=allowed) from None
