"""KERNEL — the error of a reached pose relative to a *box* of targets (region certificates,
design §3a last bullet).

Review notes
------------
Input: a :class:`~roscert.verify.Proved` :class:`UnicycleReach` whose schedule has a reference
direction ``c`` (rational, non-zero) and a closed target box ``T = Tx × Ty`` (exact rationals,
metres) not containing the origin. The claim is: for **every** behaviour allowed by the schedule
and **every** ``t ∈ T`` (independently — the rule does not know how ``t`` and the schedule are
related; the instantiation must make the schedule cover every target of ``T``), the pose ``p`` at
the instant satisfies ``|p − t| ≤ distance``, ``X'_t − |t| ∈ xp_err`` and ``Y'_t ∈ yp_err``, where
``X'_t = p·u_t``, ``Y'_t = p·u_t⊥`` with ``u_t = t/|t|``, ``u⊥ = (−u_y, u_x)`` (spec §2.5
``rotateOriginTowardsF``: the frame whose X' axis points at the target).

The reach box gives ``p ∈ X × Y`` (world) and ``(a, b) = (p·u_c, p·u_c⊥) ∈ XP × YP``. Three sound
upper bounds of ``|p − t|`` are computed and the least is kept:

1. world frame: ``p − t ∈ (X − Tx) × (Y − Ty)`` (exact rationals); the square of a difference
   interval is largest at an end (convexity);
2. ``c`` frame: ``t·u_c`` and ``t·u_c⊥`` are linear in ``t``, so over ``T`` they lie between
   their values at the corners (arb balls); then as in 1.;
3. ``t`` frame: with ``δ`` the angle from ``c`` to ``t``, ``X'_t = a cos δ + b sin δ`` and
   ``Y'_t = b cos δ − a sin δ`` (rotation by ``δ``), and ``|p − t|² = (X'_t − |t|)² + Y'_t²``.
   If every corner has ``c·t > 0`` the box lies in that open half-plane, ``δ = atan2(c×t, c·t)``
   is continuous on it and (the angle being quasi-linear) its range is spanned by the corners;
   otherwise ``δ ∈ [−π, π]``. ``|t|²`` lies between the squared distance of the nearest point
   (per axis 0 if the interval holds 0, else the smaller end squared) and that of the farthest
   corner. ``cos``/``sin`` over the ``δ`` range by :func:`trig_range`; products of independent
   interval balls (arb, outward).

``xp_err`` and ``yp_err`` come from 3., each intersected with ``[−distance, distance]`` (the
two errors are the legs of a right triangle whose hypotenuse is ``|p − t|``). Results are rounded
outward to 10⁻¹² m.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from flint import arb, ctx

from roscert.agents import QInterval
from roscert.errors import SpecError
from roscert.verify._kernel._balls import ball, lower_q, trig_range, upper_q
from roscert.verify._kernel._proved import _KERNEL_TOKEN, Proved, Witness
from roscert.verify._kernel._reach import UnicycleReach

__all__ = ["TargetError", "prove_target_error"]

_ROUND = 10**12


@dataclass(frozen=True)
class TargetError:
    """The claim of :func:`prove_target_error`: for every behaviour allowed by ``reach.schedule``
    and every target ``t`` in ``target_x × target_y`` (closed, metres), the pose at ``instant``
    is within ``distance`` (metres) of ``t``, and in ``t``'s frame (spec §2.5: X' toward ``t``)
    ``X' − |t| ∈ xp_err`` and ``Y' ∈ yp_err`` (metres)."""

    reach: UnicycleReach
    instant: str
    target_x: QInterval
    target_y: QInterval
    distance: Fraction
    xp_err: QInterval
    yp_err: QInterval

    def witness_conflicts(self, witness: Witness) -> list[str]:
        """A witness pose outside the underlying reach boxes contradicts this claim too."""
        return self.reach.witness_conflicts(witness)


def _hull(values: Sequence[arb]) -> tuple[arb, arb]:
    """Exact arbs below/above every point of every ball in ``values``."""
    lo = values[0].lower()
    hi = values[0].upper()
    for v in values[1:]:
        lo = arb.min(lo, v.lower())
        hi = arb.max(hi, v.upper())
    return lo, hi


def _iv_ball(lo: arb, hi: arb) -> arb:
    """A ball containing the interval ``[lo, hi]`` (exact arbs)."""
    return lo.union(hi)


def _max_sq(lo: arb, hi: arb) -> arb:
    """An upper bound of ``v²`` over ``v ∈ [lo, hi]`` (largest at an end)."""
    return arb.max(lo * lo, hi * hi).upper()


def _q_interval(lo: Fraction, hi: Fraction) -> arb:
    return _iv_ball(ball(lo), ball(hi))


def prove_target_error(reach: Proved[UnicycleReach], target_x: QInterval, target_y: QInterval,
                       instant: str = "rest", *, prec: int = 128) -> Proved[TargetError]:
    """Bound the distance and the target-frame errors of the pose at ``instant`` (a box of
    ``reach``) relative to every target of the box ``target_x × target_y`` (see the module
    notes). The reach schedule needs a reference direction; the box must exclude the origin."""
    if not isinstance(reach, Proved) or not isinstance(reach.claim, UnicycleReach):
        raise SpecError("reach must be a kernel Proved[UnicycleReach]", field="reach",
                        allowed="the result of prove_reach")
    claim = reach.claim
    box = claim.boxes.get(instant)
    if box is None:
        raise SpecError(f"the reach proof has no box for {instant!r}", field="instant",
                        allowed=", ".join(claim.boxes))
    ref = claim.schedule.reference
    if ref is None or box.xp is None or box.yp is None:
        raise SpecError("the schedule has no reference direction (target frame)",
                        field="reference", allowed="a UnicycleSchedule with reference")
    tx, ty = target_x, target_y
    near = sum((Fraction(0) if iv.lo <= 0 <= iv.hi else min(iv.lo * iv.lo, iv.hi * iv.hi))
               for iv in (tx, ty))
    if near == 0:
        raise SpecError("the target box contains the origin", field="target",
                        allowed="a box apart from (0, 0) (nztp)")
    corners = [(x, y) for x in (tx.lo, tx.hi) for y in (ty.lo, ty.hi)]
    far = max(x * x + y * y for x, y in corners)
    cx, cy = ref

    # 1. world frame, exact
    dx = (box.x.lo - tx.hi, box.x.hi - tx.lo)
    dy = (box.y.lo - ty.hi, box.y.hi - ty.lo)
    world_sq = max(d * d for d in dx) + max(d * d for d in dy)

    with ctx.workprec(prec):
        norm_c = ball(cx * cx + cy * cy).sqrt()
        ux, uy = ball(cx) / norm_c, ball(cy) / norm_c
        # 2. reference frame
        along = _hull([ux * ball(x) + uy * ball(y) for x, y in corners])
        across = _hull([ux * ball(y) - uy * ball(x) for x, y in corners])
        frame_sq = (_max_sq(ball(box.xp.lo) - along[1], ball(box.xp.hi) - along[0])
                    + _max_sq(ball(box.yp.lo) - across[1], ball(box.yp.hi) - across[0]))
        # 3. the target's own frame
        dots = [cx * x + cy * y for x, y in corners]
        if all(d > 0 for d in dots):
            angles = [arb.atan2(ball(cx * y - cy * x), ball(d))
                      for (x, y), d in zip(corners, dots, strict=True)]
            d_lo, d_hi = _hull(angles)
        else:
            d_lo, d_hi = -arb.pi(), arb.pi()
        sa, ca = d_lo.sin_cos()
        sb, cb = d_hi.sin_cos()
        c_lo, c_hi, s_lo, s_hi = trig_range(d_lo, d_hi, sa, ca, sb, cb, arb(0), arb.pi() / 2)
        cos_d, sin_d = _iv_ball(c_lo, c_hi), _iv_ball(s_lo, s_hi)
        a = _q_interval(box.xp.lo, box.xp.hi)
        b = _q_interval(box.yp.lo, box.yp.hi)
        rho = _iv_ball(ball(near).sqrt().lower(), ball(far).sqrt().upper())
        ex = a * cos_d + b * sin_d - rho
        ey = b * cos_d - a * sin_d
        if not (ex.is_finite() and ey.is_finite() and frame_sq.is_finite()):
            raise ArithmeticError("non-finite target-error enclosure")
        own_sq = _max_sq(ex.lower(), ex.upper()) + _max_sq(ey.lower(), ey.upper())
        best_sq = arb.min(arb.min(ball(world_sq), frame_sq), own_sq)
        dist = _up(upper_q(best_sq.upper().sqrt()))
        # (X'_t − |t|)² + Y'_t² = |p − t|² ≤ dist², so each error also lies in [−dist, dist]
        xp_err = QInterval(max(-dist, _down(lower_q(ex))), min(dist, _up(upper_q(ex))))
        yp_err = QInterval(max(-dist, _down(lower_q(ey))), min(dist, _up(upper_q(ey))))
    out = TargetError(claim, instant, tx, ty, dist, xp_err, yp_err)
    return Proved(out, "target-box-error", _KERNEL_TOKEN)


def _down(q: Fraction) -> Fraction:
    return Fraction((q * _ROUND).__floor__(), _ROUND)


def _up(q: Fraction) -> Fraction:
    return Fraction((q * _ROUND).__ceil__(), _ROUND)
