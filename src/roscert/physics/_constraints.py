"""Model constraints shared by the physical models (``ICreate``, ``Train``), checked exactly on a
concrete evolution and reported as :class:`~roscert.loe.Violation`."""

from __future__ import annotations

from collections.abc import Iterable

from roscert.loe import Violation
from roscert.physics._signal import PiecewisePolynomial


def continuity_violations(signals: Iterable[tuple[str, PiecewisePolynomial]]) -> list[Violation]:
    """ROSCoq ``TContR``: physical quantities are continuous; one ``TContR`` violation per jump
    of each named signal."""
    return [Violation("TContR", (), f"{name} jumps at t = {t}")
            for name, s in signals for t in s.discontinuities()]


def derivative_violation(axiom: str, name: str, f: PiecewisePolynomial, rate_name: str,
                         rate: PiecewisePolynomial) -> Violation | None:
    """``f' = rate`` exactly (e.g. ``theta' = omega``): the two piecewise polynomials are compared
    coefficient by coefficient on the union of their knots; a violation names the first piece
    where they differ."""
    d = f.derivative()
    knots = sorted(set(d.knots) | set(rate.knots))
    for t, a, b in zip(knots, d.refined(knots).coeffs, rate.refined(knots).coeffs, strict=True):
        if a != b:
            return Violation(axiom, (), f"on the piece starting at t = {t}, {name}' has "
                             f"coefficients {[str(c) for c in a]} but {rate_name} has "
                             f"{[str(c) for c in b]}")
    return None
