"""Unicycle kinematics and the iRobot Create physical model (spec §2.1, ``src/robots/icreate.v``).

Heading ``θ(t) = ∫ω`` is exact (piecewise quadratic with rational coefficients when ω is piecewise
linear). Position ``x(t) = ∫ v cos θ``, ``y(t) = ∫ v sin θ`` is evaluated rigorously as arb balls:
on pieces where θ is linear (ω constant) by the closed form of ``∫ (v₀ + v₁s)·e^{i(θ₀+θ₁s)} ds``;
where θ is quadratic (ω ramping, Fresnel-type) by arb's validated quadrature
(``acb.integral``, Petras' algorithm with rigorous error bounds). Every rounding is outward, so
each returned ball contains the true value. A float path (:meth:`UnicyclePath.pose_float`) serves
plots and campaigns.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Protocol

import numpy as np
from flint import acb, arb, ctx

from roscert.errors import InputError, SpecError
from roscert.loe import Violation
from roscert.physics._constraints import continuity_violations, derivative_violation
from roscert.physics._signal import PiecewisePolynomial, _shift, arb_of

Q = Fraction

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


def _piece_increment_arb(v: Sequence[Fraction], th: Sequence[Fraction], h: Fraction) -> acb:
    """Ball containing ``∫_0^h (v₀ + v₁s)·exp(i θ(s)) ds`` for ``θ(s) = θ₀ + θ₁s + θ₂s²``."""
    v0 = arb_of(v[0])
    v1 = arb_of(v[1]) if len(v) > 1 else arb(0)
    t0 = arb_of(th[0])
    t1 = arb_of(th[1]) if len(th) > 1 else arb(0)
    t2 = arb_of(th[2]) if len(th) > 2 else arb(0)
    ha = arb_of(h)
    i = acb(0, 1)
    if len(th) <= 2 and (len(th) < 2 or th[1] == 0):
        # θ constant: e^{iθ₀} · ∫ v.
        return acb(t0.cos(), t0.sin()) * (v0 * ha + v1 * ha * ha / 2)
    if len(th) == 2:
        # θ linear: antiderivative of (v₀+v₁s) e^{iθ} is e^{iθ}·(−i(v₀+v₁s)/θ₁ + v₁/θ₁²).
        def prim(s: arb) -> acb:
            e = (i * (t0 + t1 * s)).exp()
            return e * (-i * (v0 + v1 * s) / t1 + v1 / (t1 * t1))
        return prim(ha) - prim(arb(0))

    def integrand(z: acb, _analytic: bool) -> acb:
        return (v0 + v1 * z) * (i * (t0 + t1 * z + t2 * z * z)).exp()  # entire: no branch cuts

    return acb.integral(integrand, 0, ha)


def _piece_increment_float(v: Sequence[float], th: Sequence[float], s: np.ndarray) -> np.ndarray:
    """``∫_0^s (v₀+v₁u) e^{iθ(u)} du`` in floats for an array of ``s`` (composite Gauss–Legendre
    with enough panels that θ varies by ≲ 1/2 rad per panel)."""
    v0, v1 = v
    t0, t1, t2 = th
    smax = float(np.max(s)) if s.size else 0.0
    var = abs(t1) * smax + abs(t2) * smax * smax
    m = max(1, math.ceil(var / 0.5))
    out = np.zeros(s.shape, dtype=complex)
    for p in range(m):
        a = s * (p / m)
        b = s * ((p + 1) / m)
        half = (b - a) / 2
        mid = (a + b) / 2
        u = mid[..., None] + half[..., None] * _GL_X
        f = (v0 + v1 * u) * np.exp(1j * (t0 + t1 * u + t2 * u * u))
        out += half * (f @ _GL_W)
    return out


class PlanarPath(Protocol):
    """A position signal ``t ↦ (x(t), y(t))`` in metres: rigorous balls and fast floats."""

    def enclose(self, t: Fraction) -> tuple[arb, arb]: ...

    def at_float(self, ts: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def sample_times(self) -> Sequence[Fraction]: ...


@dataclass(frozen=True)
class PolynomialPath:
    """A position given directly as two piecewise polynomials (e.g. fitted to recorded
    odometry, or straight-line motion); used to *check* ``x' = v cos θ`` against data."""

    x: PiecewisePolynomial
    y: PiecewisePolynomial

    def enclose(self, t: Fraction) -> tuple[arb, arb]:
        return self.x.enclose(t), self.y.enclose(t)

    def at_float(self, ts: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.x.at_float(ts), self.y.at_float(ts)

    def sample_times(self) -> Sequence[Fraction]:
        return sorted(set(self.x.knots) | set(self.y.knots))


@dataclass(frozen=True)
class UnicyclePath:
    """The unicycle position ``(x, y)(t) = (x₀, y₀) + ∫_0^t lin_vel·(cos θ, sin θ)`` (metres),
    for piecewise-linear ``lin_vel`` (m/s) and piecewise-quadratic heading ``theta`` (radians).
    """

    lin_vel: PiecewisePolynomial
    theta: PiecewisePolynomial
    x0: Fraction = Q(0)
    y0: Fraction = Q(0)
    prec: int = 128
    _knots: tuple[Fraction, ...] = field(init=False, repr=False)
    _cum: list[acb] = field(init=False, repr=False)
    _cumf: np.ndarray | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        if self.lin_vel.degree > 1:
            raise InputError(f"lin_vel must be piecewise linear, has degree {self.lin_vel.degree}",
                             field="lin_vel", allowed="degree <= 1")
        if self.theta.degree > 2:
            raise InputError(f"theta must be piecewise quadratic, has degree {self.theta.degree}",
                             field="theta", allowed="degree <= 2")
        knots = tuple(sorted(set(self.lin_vel.knots) | set(self.theta.knots)))
        object.__setattr__(self, "_knots", knots)
        object.__setattr__(self, "_cum", [])

    def _local(self, i: int) -> tuple[tuple[Fraction, ...], tuple[Fraction, ...]]:
        k = self._knots[i]
        vi = self.lin_vel.piece_index(k)
        ti = self.theta.piece_index(k)
        return (_shift(self.lin_vel.coeffs[vi], k - self.lin_vel.knots[vi]),
                _shift(self.theta.coeffs[ti], k - self.theta.knots[ti]))

    def _ensure_cum(self, upto: int) -> None:
        with ctx.workprec(self.prec):
            if not self._cum:
                self._cum.append(acb(arb_of(self.x0), arb_of(self.y0)))
            while len(self._cum) <= upto:
                i = len(self._cum) - 1
                v, th = self._local(i)
                h = self._knots[i + 1] - self._knots[i]
                self._cum.append(self._cum[-1] + _piece_increment_arb(v, th, h))

    def enclose(self, t: Fraction) -> tuple[arb, arb]:
        """Balls certainly containing ``x(t)`` and ``y(t)`` (metres) at the rational time ``t``."""
        if t < 0:
            raise InputError(f"t must be >= 0, got {t}", field="t", allowed="rational >= 0")
        i = max(j for j, k in enumerate(self._knots) if k <= t)
        self._ensure_cum(i)
        with ctx.workprec(self.prec):
            v, th = self._local(i)
            z = self._cum[i] + _piece_increment_arb(v, th, t - self._knots[i])
        return z.real, z.imag

    def heading(self, t: Fraction) -> Fraction:
        """The exact heading θ(t), radians."""
        return self.theta(t)

    def sample_times(self) -> Sequence[Fraction]:
        return self._knots

    def at_float(self, ts: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Float positions at the times ``ts`` (seconds); for plots and campaigns only."""
        t = np.asarray(ts, dtype=float)
        kf = np.array([float(k) for k in self._knots])
        locs = [self._local(i) for i in range(len(self._knots))]
        fl = [([float(c) for c in (v + (Q(0),))[:2]], [float(c) for c in (th + (Q(0), Q(0)))[:3]])
              for v, th in locs]
        if self._cumf is None:
            cum = np.zeros(len(kf), dtype=complex)
            cum[0] = complex(float(self.x0), float(self.y0))
            for i in range(len(kf) - 1):
                cum[i + 1] = cum[i] + _piece_increment_float(
                    fl[i][0], fl[i][1], np.array([kf[i + 1] - kf[i]]))[0]
            object.__setattr__(self, "_cumf", cum)
        cumf = self._cumf
        assert cumf is not None
        idx = np.clip(np.searchsorted(kf, t, side="right") - 1, 0, len(kf) - 1)
        out = cumf[idx].astype(complex)
        for i in np.unique(idx):
            sel = idx == i
            out[sel] += _piece_increment_float(fl[i][0], fl[i][1], t[sel] - kf[i])
        return out.real, out.imag


def unicycle_increment(lin_vel: PiecewisePolynomial, theta: PiecewisePolynomial, a: Fraction,
                       b: Fraction, prec: int = 128) -> tuple[arb, arb]:
    """Balls containing ``∫_a^b lin_vel·cos θ`` and ``∫_a^b lin_vel·sin θ`` (metres)."""
    if not 0 <= a <= b:
        raise InputError(f"need 0 <= a <= b, got [{a}, {b}]", field="a, b", allowed="0 <= a <= b")
    knots = [a] + [k for k in sorted(set(lin_vel.knots) | set(theta.knots)) if a < k < b] + [b]
    total = acb(0)
    with ctx.workprec(prec):
        for s, e in zip(knots, knots[1:], strict=False):
            vi, ti = lin_vel.piece_index(s), theta.piece_index(s)
            v = _shift(lin_vel.coeffs[vi], s - lin_vel.knots[vi])
            th = _shift(theta.coeffs[ti], s - theta.knots[ti])
            total += _piece_increment_arb(v, th, e - s)
    return total.real, total.imag


@dataclass(frozen=True)
class ICreate:
    """ROSCoq ``iCreate`` (spec §2.1): ``position = (x, y)`` (metres), ``theta`` (heading of the
    line from the centre to the front tip, radians), ``lin_vel`` (``linVel``, paper ``transVel``,
    m/s) and ``omega`` (rad/s), continuous functions of time with ``theta' = omega``,
    ``x' = linVel·cos θ``, ``y' = linVel·sin θ`` and everything 0 at ``t = 0``.

    Build one from velocity signals with :meth:`from_velocities` (then the relations hold by
    construction); a record assembled from other data is checked by :func:`check_icreate_physics`.
    """

    lin_vel: PiecewisePolynomial
    omega: PiecewisePolynomial
    theta: PiecewisePolynomial
    position: PlanarPath

    @classmethod
    def from_velocities(cls, lin_vel: PiecewisePolynomial, omega: PiecewisePolynomial
                        ) -> ICreate:
        """The unique iCreate evolution (zero initial pose) driven by these velocity signals."""
        for name, s in (("lin_vel", lin_vel), ("omega", omega)):
            if not s.is_continuous():
                raise SpecError(f"{name} jumps at t = {s.discontinuities()[0]}; physical "
                                f"quantities are continuous (TContR)", field=name,
                                allowed="a continuous piecewise-linear signal")
        theta = omega.integral(0)
        return cls(lin_vel, omega, theta, UnicyclePath(lin_vel, theta))

    def pose(self, t: Fraction) -> tuple[arb, arb, Fraction]:
        """``(x, y, θ)`` at time ``t``: balls for the position, the exact heading."""
        x, y = self.position.enclose(t)
        return x, y, self.theta(t)


def check_icreate_physics(ic: ICreate, horizon: Fraction | None = None) -> list[Violation]:
    """Check the iCreate model constraints (spec §2.1) on a concrete evolution.

    * continuity of ``lin_vel``, ``omega``, ``theta`` (``TContR``);
    * zero initial state (``initialVel`` and the origin pose);
    * ``theta' = omega``: exact comparison of piecewise polynomials;
    * ``x' = linVel cos θ``, ``y' = linVel sin θ``: at every breakpoint ``t_k`` of any signal (up to
      ``horizon``, default one second past the last breakpoint) the ball for ``x(t_k) − x(t_{k−1})``
      must overlap the ball for ``∫ linVel cos θ`` over the same interval (a reported violation is
      certain: disjoint balls prove the relation false).
    """
    named = (("lin_vel", ic.lin_vel), ("omega", ic.omega), ("theta", ic.theta))
    out = continuity_violations(named)
    for name, s in named:
        if s(0) != 0:
            out.append(Violation("iCreate.initial", (), f"{name}(0) = {s(0)}, must be 0"))
    x0, y0 = ic.position.enclose(Q(0))
    if not (x0.contains(0) and y0.contains(0)):
        out.append(Violation("iCreate.initial", (), f"position(0) = ({x0}, {y0}), must be 0"))
    bad = derivative_violation("iCreate.theta'=omega", "theta", ic.theta, "omega", ic.omega)
    if bad is not None:
        out.append(bad)
    times = sorted(set(ic.lin_vel.knots) | set(ic.theta.knots) | set(ic.position.sample_times()))
    last = times[-1] + 1 if horizon is None else horizon
    times = [t for t in times if t <= last] + ([last] if times[-1] < last else [])
    prev = times[0]
    px, py = ic.position.enclose(prev)
    for t in times[1:]:
        cx, cy = ic.position.enclose(t)
        ix, iy = unicycle_increment(ic.lin_vel, ic.theta, prev, t)
        if not (cx - px).overlaps(ix):
            out.append(Violation("iCreate.x'=linVel*cos(theta)", (),
                                 f"x({t}) - x({prev}) = {cx - px} but the integral is {ix}"))
        if not (cy - py).overlaps(iy):
            out.append(Violation("iCreate.y'=linVel*sin(theta)", (),
                                 f"y({t}) - y({prev}) = {cy - py} but the integral is {iy}"))
        prev, px, py = t, cx, cy
    return out



@dataclass(frozen=True)
class UnicycleModel:
    """The iCreate physical model as a CPS declares it: actuated signals ``lin_vel`` and
    ``omega`` (both 0 at time 0); :meth:`assemble` integrates them into an :class:`ICreate`."""

    def initial_signals(self) -> dict[str, Fraction]:
        return {"lin_vel": Q(0), "omega": Q(0)}

    def assemble(self, signals: Mapping[str, PiecewisePolynomial]) -> ICreate:
        return ICreate.from_velocities(signals["lin_vel"], signals["omega"])
