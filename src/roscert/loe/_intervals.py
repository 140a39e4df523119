"""Intervals whose ends are each open or closed: delay bounds (``accDelDelay``), send windows,
the times a plant may choose. One membership test and one emptiness test for all of them."""

from __future__ import annotations

from fractions import Fraction

__all__ = ["in_interval", "interval_empty"]


def in_interval(t: Fraction | int, lo: Fraction | int, hi: Fraction | int,
                lo_open: bool = False, hi_open: bool = False) -> bool:
    """Whether ``lo < t`` (``lo <= t`` when the low end is closed) and ``t < hi`` (``t <= hi``
    when the high end is closed); exact comparisons, in the values' unit (e.g. seconds)."""
    above = t > lo if lo_open else t >= lo
    under = t < hi if hi_open else t <= hi
    return above and under


def interval_empty(lo: Fraction | int, hi: Fraction | int, lo_open: bool = False,
                   hi_open: bool = False) -> bool:
    """Whether no value lies in the interval: ``hi < lo``, or ``hi == lo`` with an open end."""
    return hi < lo or (hi == lo and (lo_open or hi_open))
