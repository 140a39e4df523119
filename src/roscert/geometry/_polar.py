"""Polar coordinates and frame rotation (ROSCoq ``src/CartCR.v``, ``src/CartIR.v``; spec §2.4,
§2.5, §4.2), generic over the number type through :class:`roscert.reals.Field`.

The number type is inferred from the components when no ``field`` is given: arb balls use
``BallField(ctx.prec)``; ``int``, ``Fraction`` and :class:`~roscert.reals.Real` use
:data:`~roscert.reals.REALS` (rational components keep ROSCoq's exact branches).
"""

from __future__ import annotations

from typing import Any

from flint import arb, ctx

from roscert.errors import DomainError
from roscert.geometry._vectors import Cart2D, Polar2D
from roscert.reals import REALS, BallField, Field, qsign

__all__ = ["cart2polar", "norm", "polar2cart", "polar_theta", "polar_theta_sign",
           "rotate_origin_towards"]


def _field(values: tuple[Any, ...], field: Field[Any] | None) -> Field[Any]:
    if field is not None:
        return field
    if any(isinstance(v, arb) for v in values):
        return BallField(ctx.prec)
    return REALS


def norm(c: Cart2D[Any], field: Field[Any] | None = None) -> Any:
    """``|c| = sqrt(X² + Y²)`` (ROSCoq ``|c|``), e.g. metres; exact for rational components whose
    squared norm is a rational square (``|(3, 4)| = 5``)."""
    f = _field((c.x, c.y), field)
    return f.sqrt(f.add(f.mul(c.x, c.x), f.mul(c.y, c.y)))


def polar_theta(c: Cart2D[Any], field: Field[Any] | None = None) -> Any:
    """ROSCoq ``polarTheta`` (lemma ``Cart2PolarAngleRange``: in ``[−π, π]`` radians):
    ``x = 0`` ↦ ``π·QSign(y, 1/2)`` (so the origin ↦ π/2); else ``α = arctan(y/x)`` and for
    ``x < 0`` ``α + QSign(y, π)`` (the negative x-axis ↦ π).  Exact branches on rational
    components; balls straddling a branch raise ``BranchUndecided``."""
    f = _field((c.x, c.y), field)
    return f.atan2(c.y, c.x)


def polar_theta_sign(c: Cart2D[Any], field: Field[Any] | None = None) -> int:
    """ROSCoq ``polarθSign(target) = QSign(Y target, 1)`` ∈ {+1, −1} (lemma
    ``polarθSignCorr1``: ``|polarTheta t| · polarθSign t = polarTheta t``)."""
    if field is not None:
        return -1 if field.is_negative(c.y) else 1
    return int(qsign(c.y, 1))


def cart2polar(c: Cart2D[Any], field: Field[Any] | None = None) -> Polar2D[Any]:
    """ROSCoq ``Cart2Polar c = {rad = |c|, θ = polarTheta c}``."""
    f = _field((c.x, c.y), field)
    return Polar2D(norm(c, f), polar_theta(c, f))


def polar2cart(p: Polar2D[Any], field: Field[Any] | None = None) -> Cart2D[Any]:
    """ROSCoq ``Polar2Cart p = (rad·cos θ, rad·sin θ)`` (inverse of :func:`cart2polar`,
    ``Cart2Polar2CartID``)."""
    f = _field((p.rad, p.theta), field)
    return Cart2D(f.mul(p.rad, f.cos(p.theta)), f.mul(p.rad, f.sin(p.theta)))


def rotate_origin_towards(target: Cart2D[Any], p: Cart2D[Any],
                          field: Field[Any] | None = None) -> Cart2D[Any]:
    """Coordinates of ``p`` in the frame whose X' axis points from the origin toward ``target``
    (ROSCoq ``rotateOriginTowardsF``, spec §2.5): with ``u = target/|target|``,
    ``X' = u_x·x + u_y·y`` and ``Y' = u_x·y − u_y·x`` (metres).  ``target`` must be non-zero
    (hypothesis ``nztp : 0 < |target|``)."""
    f = _field((target.x, target.y, p.x, p.y), field)
    if f is REALS:
        from roscert.reals import Real

        tx, ty = Real(target.x), Real(target.y)
        if tx.exact_value == 0 and ty.exact_value == 0:
            raise DomainError("rotate_origin_towards: the target is the origin (nztp needs "
                              "0 < |target|)", field="target", allowed="a non-zero vector")
    n = norm(target, f)
    xr = f.div(f.add(f.mul(target.x, p.x), f.mul(target.y, p.y)), n)
    yr = f.div(f.sub(f.mul(target.x, p.y), f.mul(target.y, p.x)), n)
    return Cart2D(xr, yr)
