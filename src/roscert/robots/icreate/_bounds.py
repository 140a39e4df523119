"""The paper's closed-form bounds (ROSCoq ``examples/icreateMoveToLoc/correctness.v``, spec §2.5),
evaluated rigorously: exact rationals where the formula is rational, arb balls (128 bits, outward)
otherwise, reported as intervals of exact rationals that contain the true value.

These numbers are **the paper's** claims (proved in Coq about the specs, under the hypotheses of
§2.5, *at* ``mt3`` — the receipt of the last stop command), not roscert's proof: roscert computes
its own boxes with :mod:`roscert.verify` and compares (``docs/icreate-bounds.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from flint import arb, ctx, fmpq

from roscert.agents import QInterval
from roscert.geometry import Cart2D, Polar2D, norm, polar_theta, polar_theta_sign
from roscert.reals import REALS, Real, simple_approximate_err
from roscert.robots.icreate._params import ICreateParams

Q = Fraction
_PREC = 128


def _ball(q: Fraction | int) -> arb:
    q = Fraction(q)
    return arb(fmpq(q.numerator, q.denominator))


def _exact(x: arb) -> Fraction:
    m, e = x.mid().man_exp()
    mi, ei = int(m), int(e)
    return Fraction(mi << ei) if ei >= 0 else Fraction(mi, 1 << -ei)


def _iv(x: arb) -> QInterval:
    """The exact interval ``[lower, upper]`` of a ball."""
    if not x.is_finite():
        raise ArithmeticError(f"non-finite bound {x}")
    return QInterval(_exact(x.lower()), _exact(x.upper()))


def _sum_range(*terms: tuple[arb, QInterval]) -> QInterval:
    """The exact-end-point interval containing ``Σ c·v`` for ``v`` ranging over each interval
    (independently), ``c`` a ball."""
    lo, hi = arb(0), arb(0)
    for c, iv in terms:
        a, b = c * _ball(iv.lo), c * _ball(iv.hi)
        lo = lo + arb.min(a, b).lower()
        hi = hi + arb.max(a, b).upper()
    return QInterval(_exact(lo.lower()), _exact(hi.upper()))


@dataclass(frozen=True)
class PaperBox:
    """The paper's box for the pose at ``mt3`` (spec §2.5 final results), as exact intervals:
    target frame ``xp`` (X', ``Ev3X'DiffLb``/``Ev3X'DiffUb``), ``yp`` (Y', ``Ev3Y'``), ``phi``
    (θ − idealθ, ``ThetaEv2To3P``), and the world-frame hull ``x``, ``y``, ``theta`` of that box."""

    xp: QInterval
    yp: QInterval
    phi: QInterval
    x: QInterval
    y: QInterval
    theta: QInterval
    instant: str = "mt3"
    label: str = "paper"

    def coordinates(self) -> dict[str, QInterval]:
        return {"x": self.x, "y": self.y, "theta": self.theta, "xp": self.xp, "yp": self.yp,
                "phi": self.phi}


@dataclass(frozen=True)
class PaperBounds:
    """Every closed-form quantity of spec §2.5 for one target (ROSCoq names; seconds, metres,
    radians). Rational quantities are exact :class:`~fractions.Fraction`; the others are
    :class:`~roscert.agents.QInterval` enclosures."""

    r2q_prec: Fraction            # R2QPrec = (delEps + 1/2)/delRes
    e2e_del_var: Fraction         # E2EDelVar = 2(sendTimeAcc + delivDelayVar)
    time_err: Fraction            # timeErr = R2QPrec + E2EDelVar
    ideal_theta: QInterval        # idealθ = optimalTurnAngle = polarTheta target
    target_norm: QInterval        # |target|
    rot_duration: QInterval       # |idealθ| / rotspeed
    trans_duration: QInterval     # |target| / linspeed
    ev01_time_gap_ub: QInterval   # rotDuration + timeErr
    ev23_time_gap_ub: QInterval   # transDuration + timeErr
    ev23_time_gap_lb: QInterval   # transDuration − timeErr
    theta_err_turn: QInterval     # θErrTurn
    theta_err_trans: QInterval    # θErrTrans
    big_theta: QInterval          # Θ = θErrTrans + θErrTurn
    err_y: QInterval              # ErrY'
    x_diff_ub: QInterval          # X'DiffUB
    x_diff_lb: QInterval          # X'DiffLB
    theta_err_turn_corrected: QInterval   # spec/findings.md item 3 (no double rotspeed·reacTime)
    theta_err_le_90: bool         # hypothesis ThetaErrLe90 (Θ ≤ π/2), decided rigorously
    box: PaperBox                 # the box at mt3 they imply


def _span(a: Fraction, b: Fraction) -> QInterval:
    """``[a, b]``; when ``ThetaErrLe90`` fails the closed forms can cross (``sin Θ < 0`` for
    ``Θ > π``), and the (then unbacked) box is the span of the two end points instead of an
    error, so that the hypothesis itself is what gets reported."""
    return QInterval(min(a, b), max(a, b))


def paper_bounds(target: Cart2D[Fraction], params: ICreateParams) -> PaperBounds:
    """Evaluate the paper's bounds for ``target`` (metres, relative to the start pose).
    Needs ``0 < |target|`` (``nztp``); does not raise when ``ThetaErrLe90`` fails (see
    ``theta_err_le_90``): the box is then not backed by the paper's proof."""
    p = params
    w = p.rotspeed * polar_theta_sign(target)
    ev_turn, ew_turn = p.eps(Polar2D(Q(0), w))
    ev_drive, ew_drive = p.eps(Polar2D(p.linspeed, Q(0)))
    r2q = simple_approximate_err(p.del_res, p.del_eps)
    e2e = 2 * p.e2e_del_var
    time_err = r2q + e2e
    theta_r: Real = polar_theta(target, REALS)
    norm_r: Real = norm(target, REALS)
    with ctx.workprec(_PREC):
        theta = Real(theta_r).ball(_PREC)
        dist = Real(norm_r).ball(_PREC)
        if not dist > 0:
            raise ArithmeticError("paper_bounds needs a non-zero target (nztp)")
        abs_theta = abs(theta)
        rs, ls, te, rt = _ball(p.rotspeed), _ball(p.linspeed), _ball(time_err), _ball(p.reac_time)
        evt, ewt, evd, ewd = _ball(ev_turn), _ball(ew_turn), _ball(ev_drive), _ball(ew_drive)
        rot = abs_theta / rs
        trans = dist / ls
        g01 = rot + te
        g23u = trans + te
        g23l = trans - te
        th_turn = rs * (te + 2 * rt) + ewt * (te + rt) + (ewt / rs) * abs_theta
        th_turn_corr = (rs + ewt) * (te + rt) + (ewt / rs) * abs_theta
        th_trans = ewd * g23u
        big = th_trans + th_turn
        turn_drift = evt * (rt + g01)
        err_y = turn_drift + big.sin() * (dist + g23u * evd + ls * te)
        x_ub = turn_drift + g23u * evd + ls * te
        x_lb = turn_drift + dist * (1 - big.cos()) + big.cos() * (g23l * evd + ls * rt + te * ls
                                                                 - evd * rt)
        le_90 = bool(big <= arb.pi() / 2)
        # the mt3 box, target frame, then its world-frame hull (x = u_x·X' − u_y·Y', …); end
        # points are taken from separate balls (a union's radius would be rounded to 30 bits)
        xp = _span(_exact((dist - x_lb).lower()), _exact((dist + x_ub).upper()))
        yp = _span(_exact((-err_y).lower()), _exact(err_y.upper()))
        phi = QInterval(_exact((-big).lower()), _exact(big.upper()))
        ux, uy = theta.cos(), theta.sin()
        x = _sum_range((ux, xp), (-uy, yp))
        y = _sum_range((uy, xp), (ux, yp))
        th = QInterval(_exact((theta - big).lower()), _exact((theta + big).upper()))
        box = PaperBox(xp, yp, phi, x, y, th)
        return PaperBounds(r2q, e2e, time_err, _iv(theta), _iv(dist), _iv(rot), _iv(trans),
                           _iv(g01), _iv(g23u), _iv(g23l), _iv(th_turn), _iv(th_trans), _iv(big),
                           _iv(err_y), _iv(x_ub), _iv(x_lb), _iv(th_turn_corr), le_90, box)
