"""Signals over time: piecewise polynomials with exact rational breakpoints and coefficients.

A physical quantity in ROSCoq is a continuous function ``Time → ℝ`` (``TContR``, spec §1.1). The
signals a simulated plant produces are piecewise linear (velocities: ramps during the reaction
time, constants after) and their integrals are piecewise quadratic (positions of a train, the
heading θ = ∫ω of a unicycle). :class:`PiecewisePolynomial` represents all of them exactly: every
breakpoint and coefficient is a :class:`fractions.Fraction`, so values at rational times are
exact and ``θ' = ω`` can be checked by comparing polynomials, not samples.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterable, Sequence
from fractions import Fraction
from typing import Any

import numpy as np
from flint import arb

from roscert._checks import exact_rational
from roscert.errors import InputError

Q = Fraction
_DEFAULT_TOL = Q(1, 2**20)   # seconds: brackets of irrational crossing times


def _trim(cs: Sequence[Fraction]) -> tuple[Fraction, ...]:
    out = list(cs)
    while len(out) > 1 and out[-1] == 0:
        out.pop()
    return tuple(out) if out else (Q(0),)


def _horner(cs: Sequence[Fraction], s: Fraction) -> Fraction:
    acc = Q(0)
    for c in reversed(cs):
        acc = acc * s + c
    return acc


def _shift(cs: Sequence[Fraction], h: Fraction) -> tuple[Fraction, ...]:
    """Coefficients of ``p(s + h)`` given those of ``p(s)`` (Taylor shift, exact)."""
    out = list(cs)
    n = len(out)
    # Repeated synthetic division: after pass i, out[i] is the i-th Taylor coefficient at h.
    for i in range(n):
        for j in range(n - 2, i - 1, -1):
            out[j] += h * out[j + 1]
    return _trim(out)


def arb_of(q: Fraction) -> arb:
    """An arb ball containing the rational ``q`` exactly (exact when ``q`` is dyadic)."""
    if q.denominator == 1:
        return arb(q.numerator)
    return arb(q.numerator) / arb(q.denominator)


class PiecewisePolynomial:
    """A function ``[0, ∞) → ℚ`` that is a polynomial on each piece ``[t_i, t_{i+1})`` (seconds),
    the last piece extending to infinity.

    ``knots`` are the exact breakpoints ``0 = t_0 < t_1 < … < t_{n−1}``; ``coeffs[i]`` are the
    coefficients ``(c_0, c_1, …)`` of piece ``i`` in the *local* variable ``s = t − t_i``.
    Instances are immutable. At a knot the value is that of the piece starting there (right
    limit); physical quantities must be continuous, see :meth:`is_continuous`.
    """

    __slots__ = ("knots", "coeffs", "_kf")

    def __init__(self, knots: Sequence[Fraction | int], coeffs: Sequence[Sequence[Fraction | int]]):
        if len(knots) == 0 or len(knots) != len(coeffs):
            raise InputError("need one coefficient tuple per knot and at least one knot",
                             field="knots", allowed="len(knots) == len(coeffs) >= 1")
        ks = tuple(exact_rational(k, "knots") for k in knots)
        if ks[0] != 0:
            raise InputError(f"the first knot must be 0 (signals live on [0, ∞)), got {ks[0]}",
                             field="knots", allowed="knots[0] == 0")
        for a, b in zip(ks, ks[1:], strict=False):
            if not a < b:
                raise InputError(f"knots must be strictly increasing, got {a} then {b}",
                                 field="knots", allowed="strictly increasing rationals")
        self.knots: tuple[Fraction, ...] = ks
        self.coeffs: tuple[tuple[Fraction, ...], ...] = tuple(
            _trim([exact_rational(c, "coeffs") for c in cs]) if len(cs) else (Q(0),)
            for cs in coeffs)
        self._kf: np.ndarray | None = None   # float knots, built on first float evaluation

    @classmethod
    def _raw(cls, knots: tuple[Fraction, ...], coeffs: tuple[tuple[Fraction, ...], ...]
             ) -> PiecewisePolynomial:
        """An instance from already valid parts (no checks: internal fast paths only)."""
        f = object.__new__(cls)
        f.knots, f.coeffs, f._kf = knots, coeffs, None
        return f

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def constant(cls, c: Fraction | int) -> PiecewisePolynomial:
        """The constant signal ``c``."""
        return cls([0], [[c]])

    @classmethod
    def piecewise_linear(cls, points: Iterable[tuple[Fraction | int, Fraction | int]]
                         ) -> PiecewisePolynomial:
        """The continuous piecewise-linear signal through ``points`` ``(t, value)`` (strictly
        increasing times ≥ 0), constant before the first point and after the last one."""
        pts = [(exact_rational(t, "points.t"), exact_rational(v, "points.value"))
               for t, v in points]
        if not pts:
            raise InputError("piecewise_linear needs at least one point", field="points",
                             allowed="non-empty list of (time, value)")
        if pts[0][0] < 0:
            raise InputError(f"times must be >= 0, got {pts[0][0]}", field="points.t",
                             allowed="rational >= 0")
        knots: list[Fraction] = []
        coeffs: list[tuple[Fraction, ...]] = []
        if pts[0][0] > 0:
            knots.append(Q(0))
            coeffs.append((pts[0][1],))
        for (t0, v0), (t1, v1) in zip(pts, pts[1:], strict=False):
            if not t0 < t1:
                raise InputError(f"times must be strictly increasing, got {t0} then {t1}",
                                 field="points.t", allowed="strictly increasing rationals")
            knots.append(t0)
            coeffs.append((v0, (v1 - v0) / (t1 - t0)))
        knots.append(pts[-1][0])
        coeffs.append((pts[-1][1],))
        return cls(knots, coeffs).simplified()

    # -- evaluation --------------------------------------------------------------------------
    def piece_index(self, t: Fraction) -> int:
        """Index of the piece containing ``t`` (the piece starting at ``t`` if ``t`` is a knot)."""
        return bisect.bisect_right(self.knots, t) - 1

    def __call__(self, t: Fraction | int) -> Fraction:
        """The exact value at the rational time ``t`` ≥ 0 (seconds)."""
        tq = exact_rational(t, "t")
        if tq < 0:
            raise InputError(f"t must be >= 0, got {tq}", field="t", allowed="rational >= 0")
        i = self.piece_index(tq)
        return _horner(self.coeffs[i], tq - self.knots[i])

    def left_limit(self, t: Fraction) -> Fraction:
        """``lim_{s→t⁻} f(s)`` (equals ``f(t)`` for a continuous signal); ``f(0)`` at 0."""
        i = max(bisect.bisect_left(self.knots, t) - 1, 0)
        return _horner(self.coeffs[i], t - self.knots[i])

    def enclose(self, t: Fraction) -> arb:
        """An arb ball containing ``f(t)``."""
        return arb_of(self(t))

    def at_float(self, ts: Any) -> np.ndarray:
        """Fast float evaluation at an array of times (for plots and campaigns, not proofs)."""
        t = np.asarray(ts, dtype=float)
        if self._kf is None:
            self._kf = np.array([float(k) for k in self.knots])
        idx = np.clip(np.searchsorted(self._kf, t, side="right") - 1, 0, len(self.knots) - 1)
        s = t - self._kf[idx]
        deg = self.degree
        table = np.zeros((len(self.knots), deg + 1))
        for i, cs in enumerate(self.coeffs):
            table[i, :len(cs)] = [float(c) for c in cs]
        acc = np.zeros_like(t)
        for k in range(deg, -1, -1):
            acc = acc * s + table[idx, k]
        return acc

    # -- structure ---------------------------------------------------------------------------
    @property
    def degree(self) -> int:
        """The largest degree of any piece."""
        return max(len(cs) - 1 for cs in self.coeffs)

    def piece_end(self, i: int) -> Fraction | None:
        """End of piece ``i`` (``None`` for the last, unbounded piece)."""
        return self.knots[i + 1] if i + 1 < len(self.knots) else None

    def is_continuous(self) -> bool:
        """Whether adjacent pieces agree at every knot (ROSCoq quantities are continuous)."""
        for i in range(1, len(self.knots)):
            h = self.knots[i] - self.knots[i - 1]
            if _horner(self.coeffs[i - 1], h) != self.coeffs[i][0]:
                return False
        return True

    def discontinuities(self) -> list[Fraction]:
        """Knots at which the left and right limits differ."""
        out = []
        for i in range(1, len(self.knots)):
            h = self.knots[i] - self.knots[i - 1]
            if _horner(self.coeffs[i - 1], h) != self.coeffs[i][0]:
                out.append(self.knots[i])
        return out

    def simplified(self) -> PiecewisePolynomial:
        """The same function with redundant knots (where the polynomial continues) removed."""
        knots = [self.knots[0]]
        coeffs = [self.coeffs[0]]
        for k, cs in zip(self.knots[1:], self.coeffs[1:], strict=True):
            if _shift(coeffs[-1], k - knots[-1]) == cs:
                continue
            knots.append(k)
            coeffs.append(cs)
        return PiecewisePolynomial(knots, coeffs)

    def refined(self, knots: Iterable[Fraction]) -> PiecewisePolynomial:
        """The same function with extra breakpoints inserted (for aligning two signals)."""
        extra = sorted({exact_rational(k, "knots") for k in knots} - set(self.knots))
        if extra and extra[0] < 0:
            raise InputError("knots must be >= 0", field="knots", allowed="rational >= 0")
        all_knots = sorted(set(self.knots) | set(extra))
        coeffs = []
        for k in all_knots:
            i = self.piece_index(k)
            coeffs.append(_shift(self.coeffs[i], k - self.knots[i]))
        return PiecewisePolynomial(all_knots, coeffs)

    def restricted_after(self, t: Fraction, tail: PiecewisePolynomial) -> PiecewisePolynomial:
        """This signal on ``[0, t)`` followed by ``tail`` on ``[t, ∞)`` (``tail`` in absolute time)."""
        knots = [k for k in self.knots if k < t]
        coeffs = [self.coeffs[i] for i in range(len(knots))]
        ti = tail.piece_index(t)
        knots.append(t)
        coeffs.append(_shift(tail.coeffs[ti], t - tail.knots[ti]))
        for k, cs in zip(tail.knots[ti + 1:], tail.coeffs[ti + 1:], strict=True):
            knots.append(k)
            coeffs.append(cs)
        return PiecewisePolynomial(knots, coeffs).simplified()

    # -- calculus and arithmetic -------------------------------------------------------------
    def derivative(self) -> PiecewisePolynomial:
        """The piecewise derivative (exact; at knots the right derivative)."""
        return PiecewisePolynomial(self.knots, [
            [c * k for k, c in enumerate(cs)][1:] or [Q(0)] for cs in self.coeffs])

    def integral(self, initial: Fraction | int = 0) -> PiecewisePolynomial:
        """``F(t) = initial + ∫_0^t f`` — continuous, one degree higher, exact (``TBarrowQ``)."""
        acc = exact_rational(initial, "initial")
        coeffs = []
        for i, cs in enumerate(self.coeffs):
            icoef = [acc] + [c / (k + 1) for k, c in enumerate(cs)]
            coeffs.append(icoef)
            end = self.piece_end(i)
            if end is not None:
                acc = _horner(icoef, end - self.knots[i])
        return PiecewisePolynomial(self.knots, coeffs)

    def integrate(self, a: Fraction, b: Fraction) -> Fraction:
        """The exact definite integral ``∫_a^b f`` (seconds × units of f)."""
        f = self.integral()
        return f(b) - f(a)

    def _combine(self, other: PiecewisePolynomial, sign: int) -> PiecewisePolynomial:
        # f ± c and c ± f (a constant, e.g. a wall position) touch only the constant terms
        if len(other.knots) == 1 and len(other.coeffs[0]) == 1:
            c = other.coeffs[0][0] if sign > 0 else -other.coeffs[0][0]
            return PiecewisePolynomial._raw(self.knots, tuple(
                (cs[0] + c, *cs[1:]) for cs in self.coeffs))
        if len(self.knots) == 1 and len(self.coeffs[0]) == 1:
            c = self.coeffs[0][0]
            if sign > 0:
                return PiecewisePolynomial._raw(other.knots, tuple(
                    (cs[0] + c, *cs[1:]) for cs in other.coeffs))
            return PiecewisePolynomial._raw(other.knots, tuple(
                (c - cs[0], *(-x for x in cs[1:])) for cs in other.coeffs))
        knots = sorted(set(self.knots) | set(other.knots))
        a = self.refined(knots)
        b = other.refined(knots)
        coeffs = []
        for ca, cb in zip(a.coeffs, b.coeffs, strict=True):
            n = max(len(ca), len(cb))
            coeffs.append([(ca[k] if k < len(ca) else 0) + sign * (cb[k] if k < len(cb) else 0)
                           for k in range(n)])
        return PiecewisePolynomial(knots, coeffs).simplified()

    def __add__(self, other: PiecewisePolynomial) -> PiecewisePolynomial:
        return self._combine(other, 1)

    def __sub__(self, other: PiecewisePolynomial) -> PiecewisePolynomial:
        return self._combine(other, -1)

    def __neg__(self) -> PiecewisePolynomial:
        return self.scale(-1)

    def scale(self, k: Fraction | int) -> PiecewisePolynomial:
        """``k · f``."""
        kq = exact_rational(k, "k")
        return PiecewisePolynomial(self.knots, [[kq * c for c in cs] for cs in self.coeffs])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PiecewisePolynomial):
            return NotImplemented
        a, b = self.simplified(), other.simplified()
        return a.knots == b.knots and a.coeffs == b.coeffs

    def __hash__(self) -> int:
        s = self.simplified()
        return hash((s.knots, s.coeffs))

    def __repr__(self) -> str:
        return f"PiecewisePolynomial(knots={list(map(str, self.knots))}, degree={self.degree})"

    # -- exact ranges (degree ≤ 2) ----------------------------------------------------------
    def _pieces_over(self, a: Fraction, b: Fraction) -> list[tuple[int, Fraction, Fraction]]:
        """Pieces meeting ``[a, b]`` as ``(index, start, end)`` clipped to ``[a, b]``."""
        out = []
        i = self.piece_index(a)
        while True:
            end = self.piece_end(i)
            lo = max(a, self.knots[i])
            hi = b if end is None else min(b, end)
            out.append((i, lo, hi))
            if end is None or end >= b:
                return out
            i += 1

    def value_range(self, a: Fraction | int, b: Fraction | int) -> tuple[Fraction, Fraction]:
        """Exact ``(min, max)`` of ``f`` on ``[a, b]`` (closure of the values), for pieces of
        degree ≤ 2 (vertices of quadratics are rational)."""
        aq, bq = exact_rational(a, "a"), exact_rational(b, "b")
        if not 0 <= aq <= bq:
            raise InputError(f"need 0 <= a <= b, got [{aq}, {bq}]", field="a, b",
                             allowed="0 <= a <= b")
        if self.degree > 2:
            raise InputError(f"value_range is exact only for degree <= 2, signal has degree "
                             f"{self.degree}", field="signal", allowed="degree <= 2")
        vals: list[Fraction] = []
        for i, lo, hi in self._pieces_over(aq, bq):
            cs = self.coeffs[i]
            k = self.knots[i]
            vals.append(_horner(cs, lo - k))
            vals.append(_horner(cs, hi - k))  # closure: the left limit at the piece end
            if len(cs) == 3 and cs[2] != 0:
                v = -cs[1] / (2 * cs[2]) + k
                if lo < v < hi:
                    vals.append(_horner(cs, v - k))
        return min(vals), max(vals)

    def first_at_most(self, start: Fraction | int, level: Fraction | int,
                      tolerance: Fraction | int = _DEFAULT_TOL
                      ) -> tuple[Fraction, Fraction] | None:
        """A rational bracket ``(a, b)`` with ``a ≤ t* ≤ b`` and ``b − a ≤ tolerance`` (seconds)
        of ``t* = min {t ≥ start : f(t) ≤ level}``, or ``None`` if ``f > level`` on all of
        ``[start, ∞)``. Exact (``a == b``) on linear pieces and at rational roots; for degree ≤ 2
        (a quadratic crossing is bracketed with integer square roots, no floats)."""
        sq, lq = exact_rational(start, "start"), exact_rational(level, "level")
        tol = exact_rational(tolerance, "tolerance")
        if sq < 0 or tol <= 0:
            raise InputError(f"need start >= 0 and tolerance > 0, got {sq}, {tol}",
                             field="start/tolerance", allowed="start >= 0, tolerance > 0")
        if self.degree > 2:
            raise InputError(f"first_at_most is exact only for degree <= 2, signal has degree "
                             f"{self.degree}", field="signal", allowed="degree <= 2")
        i = self.piece_index(sq)
        s = sq
        while True:
            cs = self.coeffs[i]
            k = self.knots[i]
            end = self.piece_end(i)
            if _horner(cs, s - k) <= lq:
                return s, s
            root = _first_root_below(cs, s - k, None if end is None else end - k, lq, tol)
            if root is not None:
                return root[0] + k, root[1] + k
            if end is None:
                return None
            i, s = i + 1, end

    def first_at_least(self, start: Fraction | int, level: Fraction | int,
                       tolerance: Fraction | int = _DEFAULT_TOL
                       ) -> tuple[Fraction, Fraction] | None:
        """As :meth:`first_at_most` for ``min {t ≥ start : f(t) ≥ level}``."""
        return self.scale(-1).first_at_most(start, -exact_rational(level, "level"), tolerance)

    def _linear_only(self, what: str) -> None:
        if self.degree > 1:
            raise InputError(f"{what} is decided exactly for piecewise-linear signals; this one "
                             f"has degree {self.degree}", field="signal", allowed="degree <= 1")

    def first_exit(self, a: Fraction, lo: Fraction, hi: Fraction) -> Fraction | None:
        """For ``f(a) ∈ [lo, hi]``: the largest ``τ ≥ a`` with ``f ∈ [lo, hi]`` on ``[a, τ]``,
        or ``None`` if ``f`` never leaves (piecewise-linear signals; exact rational)."""
        self._linear_only("first_exit")
        i = self.piece_index(a)
        s = a
        while True:
            cs = self.coeffs[i]
            k = self.knots[i]
            v0 = _horner(cs, s - k)
            if not lo <= v0 <= hi:
                return s  # a jump out at a knot (discontinuous signal)
            end = self.piece_end(i)
            cross = _band_exit(cs, s, v0, lo, hi, forward=True)
            if cross is not None and (end is None or cross < end):
                return cross
            if end is None:
                return None
            if cross is not None and cross == end and not lo <= self.coeffs[i + 1][0] <= hi:
                return end
            i += 1
            s = end

    def last_entry(self, t: Fraction, lo: Fraction, hi: Fraction) -> Fraction:
        """For ``f(t) ∈ [lo, hi]``: the smallest ``τ ∈ [0, t]`` with ``f ∈ [lo, hi]`` on ``[τ, t]``
        (piecewise-linear signals; exact rational)."""
        self._linear_only("last_entry")
        i = self.piece_index(t)
        s = t
        while True:
            cs = self.coeffs[i]
            k = self.knots[i]
            v1 = _horner(cs, s - k)
            if not lo <= v1 <= hi:
                return s  # left limit outside: a jump at a knot
            cross = _band_exit(cs, s, v1, lo, hi, forward=False)
            if cross is not None and cross > k:
                return cross
            if i == 0:
                return Q(0)
            # continue into the previous piece from its end (its left limit at k)
            i -= 1
            s = k
            if not lo <= _horner(self.coeffs[i], s - self.knots[i]) <= hi:
                return k


def _band_exit(cs: Sequence[Fraction], s: Fraction, v: Fraction, lo: Fraction, hi: Fraction, *,
               forward: bool) -> Fraction | None:
    """Where the linear piece ``cs`` (value ``v`` at time ``s``) reaches the end of ``[lo, hi]``
    it is heading for, moving forward in time from ``s`` or (``forward=False``) backward;
    ``None`` if it is constant."""
    slope = cs[1] if len(cs) > 1 else Q(0)
    if slope == 0:
        return None
    rising = (slope > 0) == forward   # the value grows in the direction of travel
    return s + ((hi if rising else lo) - v) / slope


def breakpoints_between(signals: Iterable[PiecewisePolynomial], a: Fraction, b: Fraction
                        ) -> list[Fraction]:
    """All knots of ``signals`` strictly inside ``(a, b)``, with ``a`` and ``b``, sorted."""
    pts = {a, b}
    for f in signals:
        pts.update(k for k in f.knots if a < k < b)
    return sorted(pts)


def _isqrt_bracket(x: Fraction, tol: Fraction) -> tuple[Fraction, Fraction]:
    """Rationals ``lo ≤ √x ≤ hi`` with ``hi − lo ≤ tol`` (``x ≥ 0``; exact when ``x`` is a square)."""
    n, d = x.numerator, x.denominator
    rn, rd = math.isqrt(n), math.isqrt(d)
    if rn * rn == n and rd * rd == d:
        r = Q(rn, rd)
        return r, r
    # √(n/d) = √(n·d)/d; scale by 2^m until one unit of the last place is within tol
    m = 0
    while Q(1, d << m) > tol:
        m += 1
    root = math.isqrt((n * d) << (2 * m))
    return Q(root, d << m), Q(root + 1, d << m)


def _first_root_below(cs: Sequence[Fraction], s: Fraction, e: Fraction | None, level: Fraction,
                      tol: Fraction) -> tuple[Fraction, Fraction] | None:
    """For ``p(s) > level`` (``p`` of degree ≤ 2 in the local variable): a bracket of the first
    ``x ∈ (s, e)`` (``e`` excluded: the next piece decides there; ``None`` = ∞) with
    ``p(x) ≤ level``, or ``None``."""
    c0 = cs[0] - level
    c1 = cs[1] if len(cs) > 1 else Q(0)
    c2 = cs[2] if len(cs) > 2 else Q(0)
    if c2 == 0:
        if c1 >= 0:
            return None
        x = -c0 / c1
        return (x, x) if e is None or x < e else None
    disc = c1 * c1 - 4 * c2 * c0
    if disc < 0:
        return None  # p − level keeps the sign of p(s) − level > 0
    v = -c1 / (2 * c2)   # the vertex
    if e is None:
        if c2 > 0 and s >= v:
            return None  # convex and already rising: never comes down again
    else:
        # an entry before e exists iff min over [s, e] is < 0, or = 0 somewhere other than e
        pe = _horner((c0, c1, c2), e)
        pv = _horner((c0, c1, c2), v) if s < v < e else None
        m = pe if pv is None else min(pe, pv)
        if m > 0 or (m == 0 and (pv is None or pv > 0)):
            return None
    # The entry into {p ≤ level} is x = (−c1 − √disc)/(2 c2) in both cases (the smaller root of
    # a convex p, the larger of a concave one); it is monotone in √disc.
    lo_r, hi_r = _isqrt_bracket(disc, tol * 2 * abs(c2))
    x1, x2 = (-c1 - hi_r) / (2 * c2), (-c1 - lo_r) / (2 * c2)
    a, b = min(x1, x2), max(x1, x2)
    return max(a, s), b if e is None else min(b, e)
