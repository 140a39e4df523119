"""KERNEL — rigorous reachability of a unicycle under a schedule of velocity commands.

Model (spec §2.1, the iCreate's physics): ``θ' = ω``, ``x' = v cos θ``, ``y' = v sin θ`` from rest
at the origin with heading 0. The velocities ``v`` (m/s) and ``ω`` (rad/s) obey ``changesTo`` for
each command of a :class:`UnicycleSchedule` (spec §2.2 ``HwAgent``: reaction time ``R``,
accuracies ``ε_v``, ``ε_ω`` per command), and each command is received at an unknown time inside
an interval (send jitter, delivery delay: :func:`receive_intervals`).

Review notes (the argument, step by step)
-----------------------------------------
1. **Velocity tubes.** For every execution and every time ``s``, ``v(s)`` and ``ω(s)`` lie in the
   point-wise envelopes of :func:`changes_to_envelope` (``roscert.agents.VelocityEnvelope``), which
   are constant between their breakpoints.
2. **Heading tube.** ``θ(s) = ∫₀ˢ ω``, so ``θ_lo(s) = ∫₀ˢ ω_lo ≤ θ(s) ≤ ∫₀ˢ ω_hi = θ_hi(s)``:
   piecewise linear with exact rational breakpoints (no rounding at all).
3. **Position.** ``x(T) = ∫₀ᵀ v cos θ``. On a sub-interval ``[a, b]`` every execution has
   ``v ∈ V`` (constant bounds) and ``θ ∈ [min θ_lo, max θ_hi]`` (end points: the tube is linear
   there), so ``v cos θ ≤ sup{v·c : v ∈ V, c ∈ cos[hull]}``; :func:`trig_range` encloses
   ``cos``/``sin`` over the hull, arb balls round outward, and the sums are arb balls whose
   ``upper()``/``lower()`` bound the integral. The same for ``y`` and, with the heading shifted by
   the reference angle ``α`` (``X' = ∫ v cos(θ − α)``, ``Y' = ∫ v sin(θ − α)``, spec §2.5
   ``X'Deriv``/``Y'Deriv``), for the target frame.
4. **Instants.** *Rest* (``rest``): after the last command ``(0, 0)`` with ``ε = 0`` is surely
   obeyed (``t_last.hi + R``) both velocities are 0, so the pose at rest is the pose at that time.
   *At event k* (e.g. ``mt3`` = receipt of the last stop): ``x(t_k) = ∫₀^{t_k.lo} + ∫_{t_k.lo}^{t_k}``;
   before ``t_k`` only commands ``< k`` have been received, so the second part uses the envelopes
   of the truncated schedule, bounded by the running extremes of its partial sums (at ``t_k.lo``
   itself the part is 0). Commands ``≥ k`` are not active before ``t_k.lo``, so the first part is
   shared with the full schedule.
5. **Refinement.** Subdividing a piece into ``n`` parts shrinks the hull slack: ``sup`` over the
   hull exceeds the point-wise ``sup`` by at most ``v_max·ω_max·h`` per unit time (``sin``/``cos``
   are 1-Lipschitz), so the total slack is ``Σ v_max·ω_max·h²/n`` — reported as ``slack`` and
   driven below ``tolerance`` within ``budget`` pieces. Refinement never affects soundness.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from flint import arb, ctx

from roscert.agents import QInterval, VelocityEnvelope
from roscert.errors import SpecError
from roscert.verify._kernel._balls import (
    ball,
    floor_upper,
    lower_q,
    rational,
    rational_bounds,
    trig_range,
    upper_q,
)
from roscert.verify._kernel._proved import _KERNEL_TOKEN, Proved, Witness
from roscert.verify._kernel._tube import changes_to_envelope

__all__ = ["PoseBox", "UnicycleReach", "UnicycleSchedule", "VelocityCommand", "prove_reach"]

Q = Fraction
_ROUND = 10**12   # position bounds are rounded outward to 1e-12 m


@dataclass(frozen=True)
class VelocityCommand:
    """One velocity command of a schedule (the iCreate's ``VELOCITY`` payload ``Polar2D ℚ``):
    ``linear`` (m/s) and ``angular`` (rad/s) targets, their accuracies ``eps_linear``/``eps_angular``
    (ROSCoq ``ε_v``, ``ε_ω`` = ``motorPrec`` of this command; ≥ 0) and the interval of times at which
    the robot may receive it (seconds)."""

    receive: QInterval
    linear: Fraction
    angular: Fraction
    eps_linear: Fraction
    eps_angular: Fraction

    def __post_init__(self) -> None:
        for name in ("linear", "angular", "eps_linear", "eps_angular"):
            object.__setattr__(self, name, rational(getattr(self, name), f"command.{name}"))
        if self.eps_linear < 0 or self.eps_angular < 0:
            raise SpecError("command accuracies must be >= 0", field="command.eps",
                            allowed="rationals >= 0 (motorPrec is ℚ≥0)")

    @property
    def stops_exactly(self) -> bool:
        """``(0, 0)`` with zero accuracy (``motorPrec0``): once obeyed the robot is at rest."""
        return self.linear == 0 == self.angular and self.eps_linear == 0 == self.eps_angular


@dataclass(frozen=True)
class UnicycleSchedule:
    """A unicycle (start at rest at the origin, heading 0) and the velocity commands it receives,
    in receive order, each obeyed within ``reaction_time`` (``reacTime``, seconds) in the sense of
    ``changesTo``. ``reference`` (optional, non-zero) is the vector the target frame's X' axis points
    along (spec §2.5 ``rotateOriginTowardsF``), e.g. the iCreate's target."""

    commands: tuple[VelocityCommand, ...]
    reaction_time: Fraction
    reference: tuple[Fraction, Fraction] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "commands", tuple(self.commands))
        object.__setattr__(self, "reaction_time", rational(self.reaction_time, "reaction_time"))
        if self.reaction_time < 0:
            raise SpecError("reaction_time must be >= 0", field="reaction_time",
                            allowed="rational >= 0 (seconds)")
        if not self.commands:
            raise SpecError("a schedule needs at least one command", field="commands",
                            allowed="one or more VelocityCommand")
        for k in range(1, len(self.commands)):
            a, b = self.commands[k - 1].receive, self.commands[k].receive
            if b.lo < a.lo or b.hi < a.hi:
                raise SpecError(f"command {k} may be received before command {k - 1}",
                                field=f"commands[{k}].receive", allowed="intervals in order")
        if self.reference is not None:
            rx, ry = (rational(c, "reference") for c in self.reference)
            if rx == 0 == ry:
                raise SpecError("the reference direction is the zero vector", field="reference",
                                allowed="a non-zero vector (nztp)")
            object.__setattr__(self, "reference", (rx, ry))

    def envelopes(self, upto: int | None = None) -> dict[str, VelocityEnvelope]:
        """The ``"linear"`` and ``"angular"`` envelopes of the first ``upto`` commands (all by
        default); the last of them then governs forever."""
        cmds = self.commands[:upto]
        starts = [c.receive for c in cmds]
        zero = QInterval.point(0)
        return {
            "linear": changes_to_envelope("linear", zero, starts, [c.linear for c in cmds],
                                          [c.eps_linear for c in cmds], self.reaction_time),
            "angular": changes_to_envelope("angular", zero, starts, [c.angular for c in cmds],
                                           [c.eps_angular for c in cmds], self.reaction_time),
        }


@dataclass(frozen=True)
class PoseBox:
    """A proved box for the pose at one ``instant`` (``"rest"``, ``"mt3"``, …) whose time lies in
    ``time`` (seconds, schedule time). World frame: ``x``, ``y`` (metres), ``theta`` (radians,
    the accumulated heading, not wrapped). Target frame (when the schedule has a reference):
    ``xp`` = X', ``yp`` = Y' (metres), ``phi`` = θ − α (radians), α the reference angle."""

    instant: str
    time: QInterval
    x: QInterval
    y: QInterval
    theta: QInterval
    xp: QInterval | None = None
    yp: QInterval | None = None
    phi: QInterval | None = None

    def coordinates(self) -> dict[str, QInterval]:
        """The non-empty coordinates by name (``x``, ``y``, ``theta``, ``xp``, ``yp``, ``phi``)."""
        out = {"x": self.x, "y": self.y, "theta": self.theta}
        for k in ("xp", "yp", "phi"):
            v = getattr(self, k)
            if v is not None:
                out[k] = v
        return out


@dataclass(frozen=True)
class UnicycleReach:
    """The claim of :func:`prove_reach`: for **every** behaviour allowed by ``schedule`` (velocity
    envelopes, receive-time intervals), the pose at each instant lies in ``boxes[instant]``.

    ``heading_tube`` — ``(t, θ_lo(t), θ_hi(t))`` at the breakpoints (exact, linear in between) of
    the full schedule; ``position_tube`` — ``(t, x-interval, y-interval)`` at the same fixed times;
    ``pieces`` — sub-intervals integrated; ``slack`` — bound on the refinement slack of each
    position bound (metres, step 5 of the module notes)."""

    schedule: UnicycleSchedule
    boxes: Mapping[str, PoseBox]
    heading_tube: tuple[tuple[Fraction, Fraction, Fraction], ...]
    position_tube: tuple[tuple[Fraction, QInterval, QInterval], ...]
    pieces: int
    slack: Fraction
    envelopes: Mapping[str, VelocityEnvelope] = field(default_factory=dict)

    def witness_conflicts(self, witness: Witness) -> list[str]:
        """Instants where the witness's pose is certainly outside the proved box."""
        out: list[str] = []
        for name, pose in witness.poses.items():
            box = self.boxes.get(name)
            if box is None:
                continue
            for coord, val, iv in zip(("x", "y", "theta"), pose, (box.x, box.y, box.theta),
                                      strict=True):
                lo, hi = rational_bounds(val, "witness pose")
                if hi < iv.lo or lo > iv.hi:
                    out.append(f"{name}.{coord} = [{_dec(lo)}, {_dec(hi)}] is outside "
                               f"the proved [{_dec(iv.lo)}, {_dec(iv.hi)}]")
        return out


def _dec(q: Fraction) -> str:
    """``q`` to 6 decimals (for messages only; exact integer arithmetic, no floats)."""
    n = round(q * 10**6)
    sign, n = ("-" if n < 0 else ""), abs(n)
    return f"{sign}{n // 10**6}.{n % 10**6:06d}"


def _out_lo(q: Fraction) -> Fraction:
    return Fraction((q * _ROUND).__floor__(), _ROUND)


def _out_hi(q: Fraction) -> Fraction:
    return Fraction((q * _ROUND).__ceil__(), _ROUND)


# -- elementary pieces -------------------------------------------------------------------------

@dataclass(frozen=True)
class _Elem:
    a: Fraction
    b: Fraction
    v: QInterval
    w: QInterval


def _slack_rate(e: _Elem) -> Fraction:
    """``max|v| · max|ω|`` on ``e``: a piece of length ``h`` has refinement slack at most
    ``h² ·`` this (zero when the robot cannot move or cannot turn there)."""
    return max(abs(e.v.lo), abs(e.v.hi)) * max(abs(e.w.lo), abs(e.w.hi))


def _elements(env: Mapping[str, VelocityEnvelope], t0: Fraction, t1: Fraction,
              extra: Sequence[Fraction] = ()) -> list[_Elem]:
    pts = {t0, t1}
    for e in env.values():
        pts.update(p for p in e.breakpoints() if t0 < p < t1)
    pts.update(p for p in extra if t0 < p < t1)
    ts = sorted(pts)
    out = []
    for a, b in zip(ts, ts[1:], strict=False):
        m = (a + b) / 2
        out.append(_Elem(a, b, env["linear"].bounds_at(m), env["angular"].bounds_at(m)))
    return out


# -- integration -------------------------------------------------------------------------------
#
# On one piece [a, b] the heading bounds are linear: θ_lo(s) = θ_lo(a) + ω_lo·(s − a), the same
# for θ_hi. Every integrand is v·cos(θ − γ) with γ = β + j·π/2 (sin(θ − β) = cos(θ − β − π/2);
# β = 0 for the world frame, β = α for the target frame) and v, θ in their tubes. Write
# F_γ(s) = sup cos(θ − γ) over θ ∈ [θ_lo(s), θ_hi(s)] (the inf is −F_{γ+π}). Cases, per piece:
#
# * a maximum point γ + 2kπ is inside the tube throughout the piece: F_γ ≡ 1;
# * no maximum point in the hull [min θ_lo, max θ_hi]: F_γ = max(cos(θ_lo − γ), cos(θ_hi − γ)),
#   attained along one *fixed* bound trajectory when either cos is monotone on the hull (no
#   minimum point γ + π + 2kπ there; the sign of sin at any point says which end) or a minimum
#   point is inside the tube throughout and the same bound stays farther from it at both ends
#   (the distances are linear in s; cos is symmetric about the minimum);
# * otherwise undecided.
# Along a fixed trajectory ∫ cos(θ_e(s) − γ) ds = h·sinc(ω_e·h/2)·cos(θ_e(mid) − γ) exactly. The
# product with v ∈ [v_lo, v_hi] picks a fixed end of V once the sign of F is constant on the
# piece (no zero of cos(· − γ) on the trajectory). Undecided quantities fall back to the hull
# bound (constant over the piece; slack ≤ h²·v_max·ω_max) and the piece is bisected until its
# slack is below its share of ``tolerance`` (proportional to length) or the ``budget`` is spent.


class _Budget:
    __slots__ = ("left", "pieces", "slack")

    def __init__(self, budget: int) -> None:
        self.left = budget
        self.pieces = 0
        self.slack = arb(0)


class _Sums:
    """Running arb sums of the lower and upper bounds of the position integrals, one pair per
    coordinate (world cos/sin, then reference cos/sin), with running extremes for windows."""

    __slots__ = ("lo", "hi", "min_lo", "max_hi")

    def __init__(self, n: int) -> None:
        self.lo = [arb(0)] * n
        self.hi = [arb(0)] * n
        self.min_lo = [arb(0)] * n
        self.max_hi = [arb(0)] * n

    def add(self, lo_terms: Sequence[arb], hi_terms: Sequence[arb], running: bool) -> None:
        for i in range(len(self.lo)):
            self.lo[i] = self.lo[i] + lo_terms[i]
            self.hi[i] = self.hi[i] + hi_terms[i]
            if running:
                lo_l = self.lo[i].lower()
                if lo_l < self.min_lo[i]:
                    self.min_lo[i] = lo_l
                hi_u = self.hi[i].upper()
                if hi_u > self.max_hi[i]:
                    self.max_hi[i] = hi_u


def _sup_inf_box(vlo: arb, vhi: arb, c_lo: arb, c_hi: arb) -> tuple[arb, arb]:
    """``sup`` and ``inf`` of ``v·c`` over the box ``[vlo, vhi] × [c_lo, c_hi]``."""
    p = (vlo * c_lo, vlo * c_hi, vhi * c_lo, vhi * c_hi)
    return (arb.max(arb.max(p[0], p[1]), arb.max(p[2], p[3])).upper(),
            arb.min(arb.min(p[0], p[1]), arb.min(p[2], p[3])).lower())


def _sign(x: arb) -> int:
    """1 or −1 if the ball is certainly positive or negative, 0 if undecided."""
    return 1 if x > 0 else (-1 if x < 0 else 0)


def _has(k0: int, k1: int, r: int) -> bool:
    """Whether some integer ``k ∈ [k0, k1]`` has ``k ≡ r (mod 4)``."""
    if k1 < k0:
        return False
    return k1 - k0 >= 3 or any(k % 4 == r % 4 for k in range(k0, k1 + 1))


def _only(k0: int, k1: int, r: int) -> int | None:
    """The unique ``k ∈ [k0, k1]`` with ``k ≡ r (mod 4)``, if exactly one."""
    ks = [k for k in range(k0, min(k1, k0 + 7) + 1) if k % 4 == r % 4]
    return ks[0] if len(ks) == 1 and k1 - k0 < 8 else None


# cos(x − jπ/2) and sin(x − jπ/2) in terms of (sin x, cos x)
def _cos_j(j: int, sc: tuple[arb, arb]) -> arb:
    s, c = sc
    return (c, s, -c, -s)[j % 4]


def _sin_j(j: int, sc: tuple[arb, arb]) -> arb:
    s, c = sc
    return (s, -c, -s, c)[j % 4]


@dataclass(frozen=True, slots=True)
class _Frame:
    """Quarter-point bookkeeping of one frame on one piece: possible indices in the hull
    (``k0..k1``), certain indices inside the tube throughout (``i0..i1``), possible indices along
    each bound trajectory (``traj[0]`` lower, ``traj[1]`` upper)."""

    index: int
    shift: arb | None
    k0: int
    k1: int
    i0: int
    i1: int
    traj: list[tuple[int, int]]


@dataclass(frozen=True, slots=True)
class _PieceData:
    """One piece: length ``hb``; trig of the heading bounds at its midpoint (``mids[0]`` lower,
    ``mids[1]`` upper, per frame); ``h·sinc(ω·h/2)`` per bound; ``θ_lo + θ_hi`` at both ends; the
    midpoint bounds and the slopes (all balls)."""

    hb: arb
    mids: tuple[list[tuple[arb, arb]], list[tuple[arb, arb]]]
    integ: tuple[arb, arb]
    ends_sum: tuple[arb, arb]
    tl_m: arb
    th_m: arb
    wl: arb
    wh: arb


def _v_sup(vlo: arb, vhi: arb, v: QInterval, up: tuple[arb, int] | None,
           dn: tuple[arb, int] | None) -> arb | None:
    """``∫ sup_v v·f`` from ``∫f*`` and ``∫f_*`` (with their constant signs), or None when the
    best end of ``V`` is not fixed on the piece."""
    if v.lo >= 0:
        if up is None:
            return None
        return (vhi if up[1] > 0 else vlo) * up[0]
    if v.hi <= 0:
        if dn is None:
            return None
        return (vhi if dn[1] > 0 else vlo) * dn[0]
    if dn is not None and dn[1] > 0 and up is not None:
        return vhi * up[0]
    if up is not None and up[1] < 0 and dn is not None:
        return vlo * dn[0]
    return None


class _Integrator:
    """Integrates the position bounds over a span, piece by piece, in time order."""

    def __init__(self, shifts: list[arb | None], half_pi: arb, tolerance: Fraction,
                 budget: _Budget) -> None:
        self.shifts = shifts
        self.half_pi = half_pi
        self.tolerance = tolerance
        self.budget = budget

    def _trig(self, b: arb) -> list[tuple[arb, arb]]:
        return [(b if s is None else b - s).sin_cos() for s in self.shifts]

    def _u(self, b: arb, shift: arb | None) -> arb:
        """``(θ − shift)/(π/2)``: quarter points ``shift + kπ/2`` are the integers ``k``."""
        return (b if shift is None else b - shift) / self.half_pi

    def _possible(self, lo: arb, hi: arb, shift: arb | None) -> tuple[int, int]:
        """Integers ``k`` whose quarter point may lie in ``[lo.lower, hi.upper]``."""
        return (-floor_upper(-self._u(lo, shift).lower()),
                floor_upper(self._u(hi, shift).upper()))

    def _certain(self, lo: arb, hi: arb, shift: arb | None) -> tuple[int, int]:
        """Integers ``k`` whose quarter point certainly lies in ``[lo.upper, hi.lower]``."""
        return (-floor_upper(-self._u(lo, shift).upper()),
                floor_upper(self._u(hi, shift).lower()))

    def _sup_cos(self, j: int, fr: _Frame, pd: _PieceData) -> tuple[arb, int] | None:
        """``(∫F_γ, sign of F_γ)`` over the piece for ``γ = shift + jπ/2`` (see the notes above
        the class), or ``None`` when no fixed description is certain."""
        if _has(fr.i0, fr.i1, j):
            return pd.hb, 1                  # a maximum stays inside the tube: F ≡ 1
        if _has(fr.k0, fr.k1, j):
            return None                      # a maximum may enter or leave the tube
        m = _only(fr.k0, fr.k1, j + 2)
        if m is None and _has(fr.k0, fr.k1, j + 2):
            return None
        if m is None:
            # monotone on the hull: cos(θ − γ) increases where sin(θ − γ) < 0
            sg = _sign(_sin_j(j, pd.mids[0][fr.index]))
            if sg == 0:
                return None
            t = 1 if sg < 0 else 0
        else:
            # A minimum q inside the tube throughout: cos(θ − γ) = −cos(θ − q), so
            # F = −cos(d) with d = max(θ_hi − q, q − θ_lo) = W/2 + |D|/2, W = θ_hi − θ_lo,
            # D = θ_hi + θ_lo − 2q (linear; > 0 where the upper bound is farther).
            if not fr.i0 <= m <= fr.i1:
                return None
            q = self.half_pi * m + (0 if fr.shift is None else fr.shift)
            da, db = pd.ends_sum[0] - 2 * q, pd.ends_sum[1] - 2 * q
            if da >= 0 and db >= 0:          # ties (D = 0) are harmless: both bounds agree
                t = 1
            elif da <= 0 and db <= 0:
                t = 0
            else:
                return self._sup_near_symmetric(j, fr, pd, da, db)
        tk0, tk1 = fr.traj[t]
        if _has(tk0, tk1, j + 1) or _has(tk0, tk1, j + 3):
            return None                      # F may change sign along the trajectory
        val = _cos_j(j, pd.mids[t][fr.index])
        sg = _sign(val)
        if sg == 0:
            return None
        return pd.integ[t] * val, sg

    def _sup_near_symmetric(self, j: int, fr: _Frame, pd: _PieceData, da: arb, db: arb
                            ) -> tuple[arb, int] | None:
        """The tube is (nearly) symmetric about the minimum q, so the farther bound may switch:
        |D| ≤ Dm = max(|D(a)|, |D(b)|) (|D| is convex), hence −cos(W/2) ≤ F ≤ −cos(W/2) + Dm/2
        (−cos is increasing and 1-Lipschitz on [0, π]) and ∫ −cos(W/2) has the sinc form."""
        for tk0, tk1 in fr.traj:
            if _has(tk0, tk1, j + 1) or _has(tk0, tk1, j + 3):
                return None                  # d may cross π/2: F may change sign
        dm = arb.max(abs(da), abs(db)).upper()
        half_w_mid = (pd.th_m - pd.tl_m) / 2
        base = -(pd.hb * ((pd.wh - pd.wl) * pd.hb / 4).sinc() * half_w_mid.cos())
        integral = base.union(base + pd.hb * dm / 2)
        f_lo = -half_w_mid.cos()
        sg = _sign(f_lo.union(f_lo + dm / 2))
        if sg == 0:
            return None
        return integral, sg

    def piece(self, e: _Elem, hb: arb, wl: arb, wh: arb, tl_a: arb, th_a: arb, tl_b: arb,
              th_b: arb) -> tuple[list[arb], list[arb], bool]:
        """Lower and upper bounds of the position integrals over one piece of element ``e``
        (length ``hb``; heading bounds ``tl_*``, ``th_*`` at its ends, balls) and whether some
        bound is inexact (a hull bound)."""
        ncoord = 2 * len(self.shifts)
        if e.v.lo == 0 == e.v.hi:
            return [arb(0)] * ncoord, [arb(0)] * ncoord, False
        half = hb / 2
        tl_m, th_m = tl_a + wl * half, th_a + wh * half
        integ = (hb * (wl * half).sinc(), hb * (wh * half).sinc())   # h·sinc per bound
        vlo, vhi = ball(e.v.lo), ball(e.v.hi)
        lo_inc, hi_inc = e.w.lo >= 0, e.w.hi >= 0
        hull = (tl_a if lo_inc else tl_b, th_b if hi_inc else th_a)
        inner = (tl_b if lo_inc else tl_a, th_a if hi_inc else th_b)
        trajs = ((tl_a, tl_b) if lo_inc else (tl_b, tl_a), (th_a, th_b) if hi_inc else (th_b, th_a))
        mids = (self._trig(tl_m), self._trig(th_m))
        pd = _PieceData(hb, mids, integ, (tl_a + th_a, tl_b + th_b), tl_m, th_m, wl, wh)
        ends: list[tuple[arb, arb, arb, arb]] | None = None
        lo_out: list[arb] = []
        hi_out: list[arb] = []
        inexact = False
        for fi, shift in enumerate(self.shifts):
            k0, k1 = self._possible(hull[0], hull[1], shift)
            i0, i1 = self._certain(inner[0], inner[1], shift)
            fr = _Frame(fi, shift, k0, k1, i0, i1,
                        [self._possible(t[0], t[1], shift) for t in trajs])
            for base in (0, 1):           # cos(θ − β), then sin(θ − β) = cos(θ − β − π/2)
                up = self._sup_cos(base, fr, pd)            # ∫f*, sign of f*
                dn_neg = self._sup_cos(base + 2, fr, pd)    # ∫(−f_*), sign of −f_*
                dn = None if dn_neg is None else (-dn_neg[0], -dn_neg[1])
                sup = _v_sup(vlo, vhi, e.v, up, dn)
                # inf(v·f) = −sup(v·(−f)); (−f)* = −f_*, (−f)_* = −f*
                neg_dn = None if up is None else (-up[0], -up[1])
                inf_neg = _v_sup(vlo, vhi, e.v, dn_neg, neg_dn)
                if sup is None or inf_neg is None:
                    if ends is None:
                        ta, tb = self._trig(hull[0]), self._trig(hull[1])
                        ends = [trig_range(hull[0], hull[1], ta[i][0], ta[i][1],
                                           tb[i][0], tb[i][1], arb(0) if sh is None else sh,
                                           self.half_pi)
                                for i, sh in enumerate(self.shifts)]
                    rc_lo, rc_hi, rs_lo, rs_hi = ends[fi]
                    f_min, f_max = (rc_lo, rc_hi) if base == 0 else (rs_lo, rs_hi)
                    box_sup, box_inf = _sup_inf_box(vlo, vhi, f_min, f_max)
                    if sup is None:
                        sup = box_sup * hb
                    if inf_neg is None:
                        inf_neg = -(box_inf * hb)
                    inexact = True
                lo_out.append((-inf_neg).lower())
                hi_out.append(sup.upper())
        return lo_out, hi_out, inexact

    def run(self, elems: list[_Elem], th_lo: Fraction, th_hi: Fraction, running: bool,
            record: Any = None) -> tuple[_Sums, Fraction, Fraction, Fraction, Fraction]:
        """Integrate over ``elems`` (consecutive) from heading bounds ``[th_lo, th_hi]``. Returns
        the sums, the final heading bounds and the extremes of the heading tube over the span."""
        sums = _Sums(2 * len(self.shifts))
        if not elems:
            return sums, th_lo, th_hi, th_lo, th_hi
        # the tolerance is shared over the time the robot may both move and turn: only there can
        # a piece be inexact with positive slack (an idle wait, however long, takes no share)
        span = ball(sum((e.b - e.a for e in elems if _slack_rate(e) != 0), Fraction(0))
                    or Fraction(1))
        share_rate = ball(self.tolerance) / span
        min_lo, max_hi = th_lo, th_hi
        for e in elems:
            h0 = e.b - e.a
            th_lo_b, th_hi_b = th_lo + e.w.lo * h0, th_hi + e.w.hi * h0     # exact
            wl, wh = ball(e.w.lo), ball(e.w.hi)
            rate = ball(_slack_rate(e))
            stack = [(ball(h0), ball(th_lo), ball(th_hi), ball(th_lo_b), ball(th_hi_b), 0)]
            while stack:
                hb, tl_a, th_a, tl_b, th_b, depth = stack.pop()
                lo_t, hi_t, inexact = self.piece(e, hb, wl, wh, tl_a, th_a, tl_b, th_b)
                if inexact:
                    weight = hb * hb * rate           # slack bound of this piece
                    if weight > share_rate * hb and self.budget.left > 0:
                        self.budget.left -= 1
                        half = hb / 2
                        tl_m, th_m = tl_a + wl * half, th_a + wh * half
                        stack.append((half, tl_m, th_m, tl_b, th_b, depth + 1))
                        stack.append((half, tl_a, th_a, tl_m, th_m, depth + 1))
                        continue
                    self.budget.slack += weight
                self.budget.pieces += 1
                sums.add(lo_t, hi_t, running)
            if running:
                min_lo, max_hi = min(min_lo, th_lo_b), max(max_hi, th_hi_b)
            th_lo, th_hi = th_lo_b, th_hi_b
            if record is not None:
                record(e.b, th_lo, th_hi, sums)
        return sums, th_lo, th_hi, min_lo, max_hi


def prove_reach(schedule: UnicycleSchedule, *, events: Mapping[str, int] | None = None,
                rest: bool = True, tolerance: Fraction = Fraction(1, 10**4),
                budget: int = 20000, prec: int = 96, samples: Sequence[Fraction] = ()
                ) -> Proved[UnicycleReach]:
    """Prove boxes for the unicycle's pose under ``schedule``.

    * ``events`` — instant name → command index ``k``: a box for the pose at the receipt of
      command ``k`` (e.g. ``{"mt3": 3}`` for the iCreate's last stop);
    * ``rest`` — a box for the pose at rest after the last command (it must be ``(0, 0)`` with
      ``ε = 0``, ``motorPrec0``), named ``"rest"``;
    * ``tolerance`` — target for the refinement slack of each position bound per integration span
      (metres); ``budget`` — maximum number of bisections; ``prec`` — arb working precision (bits);
    * ``samples`` — extra times (seconds) at which ``position_tube``/``heading_tube`` are recorded
      (a finer time index, e.g. for :func:`~roscert.verify.prove_sweep`); splitting an element at
      more points keeps its velocity bounds, so soundness is unaffected.
    """
    events = dict(events or {})
    cmds = schedule.commands
    for name, k in events.items():
        if not 0 <= k < len(cmds):
            raise SpecError(f"instant {name!r} refers to command {k}", field="events",
                            allowed=f"indices 0..{len(cmds) - 1}")
        if name == "rest":
            raise SpecError("'rest' is reserved for the rest instant", field="events",
                            allowed="another name")
    tolerance = rational(tolerance, "tolerance")
    extra = [rational(t, "samples") for t in samples]
    if tolerance <= 0 or budget < 0:
        raise SpecError("tolerance must be > 0 and budget >= 0", field="tolerance",
                        allowed="tolerance > 0 metres, budget >= 0")
    if not (events or rest):
        raise SpecError("nothing to prove: no events and rest=False", field="events",
                        allowed="at least one instant")
    rest_time: Fraction | None = None
    if rest:
        if not cmds[-1].stops_exactly:
            raise SpecError("no rest instant: the last command is not (0, 0) with zero accuracy",
                            field="rest", allowed="a schedule ending with an exact stop "
                                                  "(motorPrec0), or rest=False")
        rest_time = cmds[-1].receive.hi + schedule.reaction_time
    marks = sorted({cmds[k].receive.lo for k in events.values()}
                   | ({rest_time} if rest_time is not None else set()))
    horizon = marks[-1]

    with ctx.workprec(prec):
        half_pi = arb.pi() / 2
        shifts: list[arb | None] = [None]
        alpha: arb | None = None
        if schedule.reference is not None:
            rx, ry = schedule.reference
            alpha = arb.atan2(ball(ry), ball(rx))
            shifts.append(alpha)
        nco = 2 * len(shifts)
        env = schedule.envelopes()
        bud = _Budget(budget)
        integ = _Integrator(shifts, half_pi, tolerance, bud)
        heading: list[tuple[Fraction, Fraction, Fraction]] = [(Q(0), Q(0), Q(0))]
        ptube: list[tuple[Fraction, QInterval, QInterval]] = [
            (Q(0), QInterval.point(0), QInterval.point(0))]
        at_mark: dict[Fraction, tuple[Fraction, Fraction, list[arb], list[arb]]] = {
            Q(0): (Q(0), Q(0), [arb(0)] * nco, [arb(0)] * nco)}
        mark_set = set(marks)

        def record(t: Fraction, tl: Fraction, th: Fraction, sums: _Sums) -> None:
            heading.append((t, tl, th))
            ptube.append((t, QInterval(_out_lo(lower_q(sums.lo[0])), _out_hi(upper_q(sums.hi[0]))),
                          QInterval(_out_lo(lower_q(sums.lo[1])), _out_hi(upper_q(sums.hi[1])))))
            if t in mark_set:
                at_mark[t] = (tl, th, list(sums.lo), list(sums.hi))

        integ.run(_elements(env, Q(0), horizon, [*marks, *extra]), Q(0), Q(0), False, record)

        def make_box(name: str, time: QInterval, th: tuple[Fraction, Fraction],
                     lo: list[arb], hi: list[arb]) -> PoseBox:
            def iv(i: int) -> QInterval:
                return QInterval(_out_lo(lower_q(lo[i])), _out_hi(upper_q(hi[i])))
            theta = QInterval(th[0], th[1])
            xp = yp = phi = None
            if alpha is not None:
                xp, yp = iv(2), iv(3)
                phi = QInterval(lower_q(ball(th[0]) - alpha), upper_q(ball(th[1]) - alpha))
            return PoseBox(name, time, iv(0), iv(1), theta, xp, yp, phi)

        boxes: dict[str, PoseBox] = {}
        if rest_time is not None:
            tl, th, lo, hi = at_mark[rest_time]
            boxes["rest"] = make_box("rest", QInterval(cmds[-1].receive.lo, rest_time),
                                     (tl, th), lo, hi)
        for name, k in events.items():
            iv = cmds[k].receive
            tl, th, lo, hi = at_mark[iv.lo]
            welems = _elements(schedule.envelopes(upto=k), iv.lo, iv.hi)
            wsums, _, _, mn, mx = integ.run(welems, tl, th, True)
            lo2 = [lo[i] + wsums.min_lo[i] for i in range(nco)]
            hi2 = [hi[i] + wsums.max_hi[i] for i in range(nco)]
            boxes[name] = make_box(name, iv, (mn, mx), lo2, hi2)

    claim = UnicycleReach(schedule, boxes, tuple(heading), tuple(ptube), bud.pieces,
                          upper_q(bud.slack),
                          env)
    return Proved(claim, "unicycle-tube-integration", _KERNEL_TOKEN)
