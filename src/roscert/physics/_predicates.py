"""The helper predicates of ROSCoq's ``src/core.v`` (spec §1.1) on exact rationals and signals.

``changesTo`` is the actuator primitive every velocity spec is built from. The spec quantifies
over *rational* times. For a continuous piecewise-linear signal the sets ``{s : f(s) ∈ I}`` (``I`` a
closed interval with rational ends) are finite unions of closed intervals whose ends are
breakpoints or rational crossing points, so :func:`changes_to` decides the predicate **exactly**
by examining breakpoints, interval endpoints and crossing points — no sampling.
"""

from __future__ import annotations

from fractions import Fraction

from roscert._checks import exact_rational
from roscert.errors import InputError
from roscert.physics._signal import PiecewisePolynomial


def between(b: Fraction, a: Fraction, c: Fraction, eps: Fraction) -> bool:
    """ROSCoq ``between b a c ε``: ``min(a, c − ε) ≤ b ≤ max(a, c + ε)``."""
    return min(a, c - eps) <= b <= max(a, c + eps)


def in_between_r(b: Fraction, a: Fraction, c: Fraction) -> bool:
    """ROSCoq ``inBetweenR b a c``: ``min(a, c) ≤ b ≤ max(a, c)``."""
    return min(a, c) <= b <= max(a, c)


def nbd_around(r: Fraction, c: Fraction) -> tuple[Fraction, Fraction]:
    """ROSCoq ``nbdAround r c``: the closed interval ``[r − c, r + c]`` (centre first)."""
    if c < 0:
        raise InputError(f"radius must be >= 0, got {c}", field="c", allowed="rational >= 0")
    return (r - c, r + c)


def non_neg_during(f: PiecewisePolynomial, a: Fraction, b: Fraction) -> bool:
    """ROSCoq ``nonNegDuring F a b``: ``f ≥ 0`` on ``[a, b]`` (exact for degree ≤ 2)."""
    return f.value_range(a, b)[0] >= 0


def non_pos_during(f: PiecewisePolynomial, a: Fraction, b: Fraction) -> bool:
    """ROSCoq ``nonPosDuring F a b``: ``f ≤ 0`` on ``[a, b]`` (exact for degree ≤ 2)."""
    return f.value_range(a, b)[1] <= 0


def no_sign_change_during(f: PiecewisePolynomial, a: Fraction, b: Fraction) -> bool:
    """ROSCoq ``noSignChangeDuring F a b``: ``nonNegDuring`` or ``nonPosDuring`` on ``[a, b]``."""
    lo, hi = f.value_range(a, b)
    return lo >= 0 or hi <= 0


def changes_to_witness(f: PiecewisePolynomial, tm: Fraction | int, t: Fraction | int,
                       v: Fraction | int, reac_time: Fraction | int, eps: Fraction | int
                       ) -> Fraction | None:
    """A transition time ``tr`` witnessing ROSCoq ``changesTo f tm t v R ε``, or ``None`` if
    there is none.

    ``changesTo``: some rational ``tr ∈ [tm, tm + R]`` has (i) ``|f(s) − v| ≤ ε`` for rational
    ``s ∈ [tr, t]`` and (ii) ``between(f(s), f(tm), v, ε)`` for rational ``s ∈ [tm, tr]``. Times in
    seconds; ``v``, ``ε`` in the signal's unit. Exact for piecewise-linear ``f`` (see module doc).
    The witness returned is the earliest possible ``tr``.
    """
    tmq, tq, vq = exact_rational(tm, "tm"), exact_rational(t, "t"), exact_rational(v, "v")
    rq, eq = exact_rational(reac_time, "reac_time"), exact_rational(eps, "eps")
    if rq < 0:
        raise InputError(f"reac_time must be >= 0, got {rq}", field="reac_time",
                         allowed="rational >= 0 (seconds)")
    if eq < 0:
        raise InputError(f"eps must be >= 0, got {eq}", field="eps", allowed="rational >= 0")
    f0 = f(tmq)
    b_lo, b_hi = min(f0, vq - eq), max(f0, vq + eq)   # clause (ii): between(f(s), f(tm), v, ε)
    n_lo, n_hi = vq - eq, vq + eq                      # clause (i): |f(s) − v| ≤ ε
    # Valid tr for (ii) form [tm, a]; a = first exit from B (None: never).
    a = f.first_exit(tmq, b_lo, b_hi)
    hi = tmq + rq if a is None else min(tmq + rq, a)
    if tq < tmq:
        return tmq
    if not n_lo <= f(tq) <= n_hi:
        # (i) can only hold vacuously, with tr > t; (ii) on [tm, tr] needs tr <= a.
        if hi > tq:
            return hi
        return None
    b = f.last_entry(tq, n_lo, n_hi)   # valid tr <= t for (i) form [b, t]
    tr = max(b, tmq)
    if tr <= hi:
        return tr
    return hi if hi > tq else None


def changes_to(f: PiecewisePolynomial, tm: Fraction | int, t: Fraction | int,
               v: Fraction | int, reac_time: Fraction | int, eps: Fraction | int) -> bool:
    """ROSCoq ``changesTo f tm t v reacTime ε`` (see :func:`changes_to_witness`)."""
    return changes_to_witness(f, tm, t, v, reac_time, eps) is not None
