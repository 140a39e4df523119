"""The one argument check the verifier's kernel relies on: only exact numbers enter its inputs.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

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
