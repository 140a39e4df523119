"""The computable real ``Real`` (CoRN's ``CR``) on arb balls.

A :class:`Real` is a node of an expression DAG whose leaves are exact rationals or constants
(π, e).  Every non-exact node is enclosed once, eagerly, at :data:`EAGER_BITS` when it is built;
asked for a precision ε the DAG is evaluated at one working precision per pass, every node once,
bottom-up (by recursion for DAGs up to depth 200, over a cached topological order beyond), and
each node keeps the ball of its most precise pass.  The first pass's precision is predicted from
the eager ball (its magnitude and the accuracy the expression loses), so one pass almost always
suffices; otherwise the precision is raised from the radius actually obtained until the root's
ball has radius ≤ ε/2.  The rational returned is the ball's dyadic midpoint, rounded to the grid
``2^-t ≤ ε`` when it is much longer than ε needs; either way within ε.  No floats.

Design notes (why):

* arb's ``arb(fmpq(1, 10))`` is *rounded*: rationals stay exact leaves and are enclosed at the
  pass's precision (dyadic ones exactly, once, and only when an enclosing node needs them).
* Operations on exact rationals are folded exactly, so programs on rational inputs (ROSCoq's
  ``Cart2D ℚ`` targets) keep exact values as long as the mathematics allows.
* The eager enclosure replaces a separate probe pass: small requests (a robot's ε = 10⁻⁴) are
  usually answered by it with no pass at all, and large ones get their precision from it.  It runs
  at a fixed precision, so the rational an ``approx`` returns does not depend on the caller's
  ``flint.ctx.prec``: the verifier and the ROS node compute the same commands.
* Errors, never hangs: a pass that yields a non-finite ball is diagnosed; a certain domain violation
  raises :class:`~roscert.errors.DomainError` at once, otherwise the precision is doubled up to a cap
  (:data:`PRECISION_CAP_EXTRA_BITS` beyond what the requested ε and the value's magnitude need) and
  then :class:`~roscert.errors.PrecisionError` (or ``DomainError`` for a domain that could not be
  established) names the offending sub-expression.
"""

from __future__ import annotations

import operator
from collections.abc import Callable
from fractions import Fraction
from typing import Any, Final, NoReturn, TypeAlias, cast

from flint import arb, ctx, fmpq, fmpz

from roscert.errors import DomainError, InputError, PrecisionError, UndecidableError

Arb: TypeAlias = Any  # flint.arb (python-flint ships no type stubs)
Rational: TypeAlias = int | Fraction
Operand: TypeAlias = "Real | int | Fraction"

#: A pass never runs at more than (bits needed for ε) + (bits of the value's magnitude) + this many
#: bits; past it, evaluation gives up with ``PrecisionError`` / ``DomainError`` instead of looping
#: (e.g. ``1/(sqrt(2) - sqrt(2))``, ``tan(pi/2)``, ``atan2(sin(pi), -1)``).
PRECISION_CAP_EXTRA_BITS: Final = 16384

#: Absolute ceiling on any working precision and on the size of an exact power, bits: a value
#: such as ``exp(exp(exp(9)))`` (about 2^(10^3519)) cannot be approximated to an absolute ε, and
#: ``10^10^10`` cannot be stored exactly; both end in ``PrecisionError`` instead of an overflow
#: or a hang. 2^22 bits ≈ 1.26 million decimal digits (``roscert eval`` allows 100,000).
MAX_PRECISION_BITS: Final = 1 << 22

#: Extra bits added on top of the estimated deficit when the precision is raised.
_GUARD_BITS: Final = 16
#: Precision (bits) of the eager enclosure computed when a node is built.  flint's default
#: ``ctx.prec``, so that building a node in the default context switches no precision.
EAGER_BITS: Final = 53

_EXACT: Final = 0
_CONST: Final = 1
_UN: Final = 2
_BIN: Final = 3

_NEVER: Final = -1
_ALWAYS: Final = 1 << 62  # "cached at every precision": exact dyadic leaves

_SINGLE_LINE_LIMIT: Final = 80


def _reject_operand(value: object, field: str) -> NoReturn:
    if isinstance(value, float):
        raise InputError(
            f"{field}: floats are not accepted implicitly (got {value!r}); use "
            "Real.from_float(x) for its exact binary value or Fraction('...') for a decimal",
            field=field, allowed="Real, int, Fraction")
    raise InputError(f"{field}: expected a real number, got {type(value).__name__}",
                     field=field, allowed="Real, int, Fraction")


def _to_fraction(value: object, field: str) -> Fraction | None:
    """An exact rational for ``value`` (int, Fraction, fmpz, fmpq), None for a Real, else error."""
    if isinstance(value, Fraction):
        return value
    if isinstance(value, bool):
        _reject_operand(value, field)
    if isinstance(value, int):
        return Fraction(value)
    if isinstance(value, fmpz):
        return Fraction(int(value))
    if isinstance(value, fmpq):
        return Fraction(int(value.p), int(value.q))
    if isinstance(value, Real):
        return None
    _reject_operand(value, field)


class Real:
    """A computable real number (CoRN ``CR``): a lazily evaluated expression that yields, for any
    precision ε > 0, a rational within ε of its value (:meth:`approx`).

    Construct from ``int`` or ``Fraction`` (exact), :meth:`from_float` (the float's exact binary
    value, explicitly), or by arithmetic and the functions of :mod:`roscert.reals`.  ``Real(0.5)``
    is rejected: floats never enter silently.  There is no exact ``<``/``==``/``bool`` (undecidable
    on computable reals); use :func:`roscert.reals.lt_eps` or compare rationals from ``approx``.
    """

    # _aux: the fmpq of a non-dyadic exact leaf (made when first enclosed); a constant's
    # EAGER_BITS ball (passes overwrite _ball at their precision, eager builds use this one).
    __slots__ = ("_kind", "_op", "_fn", "_a", "_b", "_q", "_aux", "_ball", "_prec", "_order",
                 "_mark", "_depth")

    _kind: int
    _op: str
    _fn: Callable[..., Arb] | None
    _a: Real | None
    _b: Real | None
    _q: Fraction | None
    _aux: Any
    _ball: Arb
    _prec: int
    _order: list[Real] | None
    _mark: int
    _depth: int

    def __new__(cls, value: Real | int | Fraction) -> Real:
        return coerce(value, "value")

    # -- construction -------------------------------------------------------------------------

    @staticmethod
    def from_float(value: float) -> Real:
        """The exact binary value of a finite float (``0.1`` becomes 3602879701896397/2^55)."""
        if not isinstance(value, float):
            raise InputError(f"from_float expects a float, got {type(value).__name__}",
                             field="value", allowed="finite float")
        if value != value or value in (float("inf"), float("-inf")):
            raise InputError(f"value: {value!r} is not a finite number", field="value",
                             allowed="finite float")
        return _exact(Fraction(value))

    @property
    def is_exact(self) -> bool:
        """True when the value is a known rational (see :attr:`exact_value`)."""
        return self._kind == _EXACT

    @property
    def exact_value(self) -> Fraction | None:
        """The rational value when it is known exactly, else None."""
        return self._q

    # -- evaluation ---------------------------------------------------------------------------

    def ball(self, prec_bits: int) -> Arb:
        """An arb ball enclosing the value, evaluated at working precision ``prec_bits`` (or the
        cached ball of a more precise pass).  The ball may be non-finite where the expression is
        not evaluable at that precision (e.g. a divisor not yet separated from zero); it always
        contains the true value."""
        if not isinstance(prec_bits, int) or isinstance(prec_bits, bool) or prec_bits < 2:
            raise InputError(f"prec_bits must be an integer ≥ 2, got {prec_bits!r}",
                             field="prec_bits", allowed="integer ≥ 2")
        if self._prec < prec_bits:
            _pass(self, prec_bits)
        return self._ball

    def approx(self, eps: Rational) -> Fraction:
        """A rational ``q`` with ``|self − q| ≤ eps`` (CoRN ``approximate``), guaranteed.

        ``eps`` is a positive ``int`` or ``Fraction``.  An exact value is returned as is;
        otherwise ``q`` is a dyadic rational with at most ``t + 64`` bits after the binary point
        (``2^-t ≤ eps``), however precise the cached ball is.  A robot-sized ``eps`` (10⁻⁷ on
        values of moderate size) is usually met by the enclosure made when the expression was
        built, with no evaluation pass.  Raises ``PrecisionError``/``DomainError`` when the
        expression cannot be evaluated within the precision cap (see
        :data:`PRECISION_CAP_EXTRA_BITS`)."""
        t = _target_bits(eps)
        if self._q is not None:
            return self._q
        # radius ≤ 2^-(t+1), and the midpoint moved by at most 2^-(t+1) (see _grid_point)
        return _round_dyadic(self._enclose(t + 1), t)

    def _topo(self) -> list[Real]:
        order = self._order
        if order is None:
            order = self._order = _topological(self)
        return order

    def _enclose(self, t: int, extra_cap: int = PRECISION_CAP_EXTRA_BITS) -> Arb:
        """A finite ball around the value with radius ≤ 2^-t (t may be negative)."""
        lim = _limit(t)
        b = self._ball
        if b is None:  # an exact leaf asked through lt_eps: enclose it
            b = _leaf_ball_at(self, max(t + _GUARD_BITS, EAGER_BITS))
        refinements = 0
        while True:
            # the next precision comes from the ball of the last pass (the eager one at first):
            # its radius shows how many bits are missing, whatever the magnitude or the loss
            p = self._prec
            if b.is_finite():
                rad = b.rad()
                if rad <= lim:
                    return b  # the eager enclosure, an earlier pass or the last one suffices
                step = _log2_upper(rad) + t + _GUARD_BITS
                if refinements:
                    step = max(step, p // 2)  # the estimate failed once: grow geometrically
            else:
                _check_certain_domain(self._topo())
                step = max(p, 64)
            refinements += 1
            nxt = p + step
            if nxt > t + extra_cap:  # the magnitude only matters near the cap
                need = t + max(0, _magnitude(b))  # bits an absolute 2^-t of this value takes
                if need >= MAX_PRECISION_BITS:
                    _fail(self, self._topo(), t)  # no pass within the ceiling can do it
                cap = min(need + extra_cap, MAX_PRECISION_BITS)
                if nxt > cap:
                    if p >= cap:
                        _fail(self, self._topo(), t)
                    nxt = cap
            _pass(self, nxt)
            b = self._ball

    # -- arithmetic ---------------------------------------------------------------------------

    def __add__(self, other: Operand) -> Real:
        return add(self, other)

    def __radd__(self, other: Operand) -> Real:
        return add(other, self)

    def __sub__(self, other: Operand) -> Real:
        return sub(self, other)

    def __rsub__(self, other: Operand) -> Real:
        return sub(other, self)

    def __mul__(self, other: Operand) -> Real:
        return mul(self, other)

    def __rmul__(self, other: Operand) -> Real:
        return mul(other, self)

    def __truediv__(self, other: Operand) -> Real:
        return div(self, other)

    def __rtruediv__(self, other: Operand) -> Real:
        return div(other, self)

    def __pow__(self, other: Operand) -> Real:
        return power(self, other)

    def __rpow__(self, other: Operand) -> Real:
        return power(other, self)

    def __neg__(self) -> Real:
        return neg(self)

    def __pos__(self) -> Real:
        return self

    def __abs__(self) -> Real:
        return rabs(self)

    # -- no exact decisions -------------------------------------------------------------------

    def _undecidable(self, what: str) -> NoReturn:
        raise UndecidableError(
            f"{what} on Real is undecidable for computable reals; use lt_eps(a, b, eps) or "
            "compare rationals from approx(x, eps)", field="comparison",
            allowed="lt_eps, approx, qsign on rationals")

    def __lt__(self, other: object) -> bool:
        self._undecidable("'<'")

    def __le__(self, other: object) -> bool:
        self._undecidable("'<='")

    def __gt__(self, other: object) -> bool:
        self._undecidable("'>'")

    def __ge__(self, other: object) -> bool:
        self._undecidable("'>='")

    def __eq__(self, other: object) -> bool:
        self._undecidable("'=='")

    def __ne__(self, other: object) -> bool:
        self._undecidable("'!='")

    def __bool__(self) -> bool:
        self._undecidable("truth value")

    __hash__ = object.__hash__

    def __repr__(self) -> str:
        return f"Real({_expr_str(self, 6)})"

    def __str__(self) -> str:
        return _expr_str(self, 6)


# -- node construction ------------------------------------------------------------------------

def _exact(q: Fraction) -> Real:
    # every slot set here, in one call: the exact folds of a program on rational inputs build
    # many leaves (most are folded into other exact values and never enclosed, so no ball yet)
    r: Real = _new_real(Real)
    r._kind = _EXACT
    r._op = "q"
    r._fn = None
    r._a = None
    r._b = None
    r._q = q
    r._aux = None
    r._ball = None
    r._prec = _NEVER
    r._order = None
    r._mark = 0
    r._depth = 0
    return r


_new_real: Final = object.__new__


def _leaf_ball(n: Real) -> Arb:
    """Enclose the exact leaf ``n`` at the current ``ctx.prec`` (dyadic values exactly, valid at
    every precision from then on)."""
    q = n._q
    assert q is not None
    num, den = q.numerator, q.denominator
    if den & (den - 1) == 0:  # dyadic: arb holds it exactly
        k = den.bit_length() - 1
        if k == 0:
            b = arb(num)  # integers convert exactly at any precision
        elif num.bit_length() <= ctx.prec:
            b = arb(num) / den  # exact: the quotient fits in the precision
        else:
            b = arb((num, -k))
        n._ball = b
        n._prec = _ALWAYS
        return b
    fq = n._aux
    if fq is None:
        fq = n._aux = fmpq(num, den)
    b = n._ball = arb(fq)  # rounded outward at ctx.prec
    n._prec = ctx.prec
    return b


def _leaf_ball_at(n: Real, p: int) -> Arb:
    old = ctx.prec
    ctx.prec = p
    try:
        return _leaf_ball(n)
    finally:
        ctx.prec = old


def _eager_arg(n: Real) -> Arb:
    """A ball of ``n`` usable by an eager enclosure (``ctx.prec`` is :data:`EAGER_BITS`)."""
    k = n._kind
    if k == _CONST:
        return n._aux  # not the last pass's possibly long ball: keep eager operations short
    if k == _EXACT and n._prec < EAGER_BITS:
        return _leaf_ball(n)
    return n._ball


def _const(op: str, fn: Callable[[], Arb]) -> Real:
    r: Real = object.__new__(Real)
    r._kind = _CONST
    r._op = op
    r._fn = fn
    r._a = None
    r._b = None
    r._q = None
    old = ctx.prec
    ctx.prec = EAGER_BITS
    try:
        r._aux = r._ball = fn()
    finally:
        ctx.prec = old
    r._prec = EAGER_BITS
    r._order = None
    r._mark = 0
    r._depth = 0
    return r


def _unary(op: str, fn: Callable[[Arb], Arb], a: Real) -> Real:
    r: Real = object.__new__(Real)
    r._kind = _UN
    r._op = op
    r._fn = fn
    r._a = a
    r._b = None
    r._q = None
    r._aux = None
    r._order = None
    r._mark = 0
    r._depth = a._depth + 1
    old = ctx.prec
    if old != EAGER_BITS:  # the default context needs no switch (setting ctx.prec costs ~0.3 µs)
        ctx.prec = EAGER_BITS
    try:
        # nodes and exact dyadic leaves (shared integers) hold a usable ball: no call
        r._ball = fn(a._ball if a._kind > _CONST or a._prec == _ALWAYS else _eager_arg(a))
    finally:
        if old != EAGER_BITS:
            ctx.prec = old
    r._prec = EAGER_BITS
    return r


def _binary(op: str, fn: Callable[[Arb, Arb], Arb], a: Real, b: Real) -> Real:
    r: Real = object.__new__(Real)
    r._kind = _BIN
    r._op = op
    r._fn = fn
    r._a = a
    r._b = b
    r._q = None
    r._aux = None
    r._order = None
    r._mark = 0
    da, db = a._depth, b._depth
    r._depth = (da if da > db else db) + 1
    old = ctx.prec
    if old != EAGER_BITS:
        ctx.prec = EAGER_BITS
    try:
        r._ball = fn(a._ball if a._kind > _CONST or a._prec == _ALWAYS else _eager_arg(a),
                     b._ball if b._kind > _CONST or b._prec == _ALWAYS else _eager_arg(b))
    finally:
        if old != EAGER_BITS:
            ctx.prec = old
    r._prec = EAGER_BITS
    return r


#: Exact leaves for small integers, shared: a leaf never changes value and its cached ball is
#: valid in every DAG, so programs that scale by ``delRes = 1000`` reuse one (and its ball).
_INT_LEAVES: dict[int, Real] = {}
_INT_LEAF_RANGE: Final = 1 << 12  # at most 8193 shared leaves


def coerce(value: object, field: str = "value") -> Real:
    """``value`` as a :class:`Real` (int/Fraction/fmpq exactly); floats and others rejected."""
    tv = type(value)  # exact type tests first: the hot path, a few ns each (no cast() calls)
    if tv is Real:
        return value  # type: ignore[return-value]
    if tv is Fraction:
        if value.denominator == 1:  # type: ignore[attr-defined]  # an integer: the shared leaf
            return _int_leaf(value.numerator)  # type: ignore[attr-defined]
        return _exact(value)  # type: ignore[arg-type]
    if tv is int:
        return _int_leaf(value)  # type: ignore[arg-type]
    if isinstance(value, Real):
        return value
    q = _to_fraction(value, field)
    assert q is not None
    return _exact(q)


def _int_leaf(n: int) -> Real:
    """The exact integer ``n``: the shared leaf when ``|n| ≤ 2^12`` (its ball is made once)."""
    r = _INT_LEAVES.get(n)
    if r is None:
        r = _exact(_coprime(n, 1))
        if -_INT_LEAF_RANGE <= n <= _INT_LEAF_RANGE:
            _INT_LEAVES[n] = r
    return r


# -- evaluation engine ------------------------------------------------------------------------

_epoch = [0]
_LIMITS: dict[int, Arb] = {}  # exact 2^-t balls, reused across requests of the same precision


def _limit(t: int) -> Arb:
    """The exact ball ``2^-t``."""
    lim = _LIMITS.get(t)
    if lim is None:
        if len(_LIMITS) > 256:
            _LIMITS.clear()
        lim = _LIMITS[t] = arb((1, -t))
    return lim


def _topological(root: Real) -> list[Real]:
    """Children before parents, each node once; iterative (deep DAGs need no recursion).
    Exact dyadic leaves, valid at every precision, are left out."""
    _epoch[0] += 1
    mark = _epoch[0]
    order: list[Real] = []
    stack = [root]
    while stack:
        n = stack[-1]
        if n._mark == mark:
            stack.pop()
            continue
        a = n._a
        if a is not None and a._mark != mark and a._prec != _ALWAYS:
            stack.append(a)
            continue
        b = n._b
        if b is not None and b._mark != mark and b._prec != _ALWAYS:
            stack.append(b)
            continue
        n._mark = mark
        order.append(n)
        stack.pop()
    return order


def _run(order: list[Real], p: int) -> None:
    """One pass at working precision ``p``: each node below ``p`` is recomputed once."""
    old = ctx.prec
    ctx.prec = p
    try:
        for n in order:
            k = n._kind
            if n._prec >= p and (k != _CONST or n._prec == p):
                continue  # cached; constants are re-rounded (arb caches them) to keep ops short
            if k == _UN:
                n._ball = n._fn(n._a._ball)  # type: ignore[misc,union-attr]
            elif k == _BIN:
                n._ball = n._fn(n._a._ball, n._b._ball)  # type: ignore[misc,union-attr]
            elif k == _EXACT:
                _leaf_ball(n)  # sets its own precision (dyadic leaves: every precision)
                continue
            else:
                n._ball = n._fn()  # type: ignore[misc]
            n._prec = p
    finally:
        ctx.prec = old


#: DAGs up to this depth are evaluated by recursion (no topological order to build: cheaper for
#: the fresh, small DAGs of a program); deeper ones by the cached order (no recursion limit).
_RECURSIVE_DEPTH: Final = 200


def _pass(root: Real, p: int) -> None:
    """One pass at working precision ``p`` over the DAG of ``root``."""
    if root._depth > _RECURSIVE_DEPTH or root._order is not None:
        _run(root._topo(), p)
        return
    old = ctx.prec
    ctx.prec = p
    try:
        _eval(root, p)
    finally:
        ctx.prec = old


def _eval(n: Real, p: int) -> Arb:
    """The ball of ``n`` at precision ``p`` (``ctx.prec`` is ``p``), recomputing each node below
    ``p`` once (shared nodes are then cached); constants are re-rounded to ``p``."""
    q = n._prec
    if q >= p and (q == p or n._kind != _CONST):
        return n._ball
    k = n._kind
    if k == _UN:
        b = n._fn(_eval(n._a, p))  # type: ignore[misc,arg-type]
    elif k == _BIN:
        b = n._fn(_eval(n._a, p), _eval(n._b, p))  # type: ignore[misc,arg-type]
    elif k == _EXACT:
        return _leaf_ball(n)
    else:
        b = n._fn()  # type: ignore[misc]
    n._ball = b
    n._prec = p
    return b


def _log2_upper(v: Arb) -> int:
    """An integer ``k`` with ``|v| < 2^k`` for an exact finite arb (a radius or bound);
    a very negative number for 0."""
    if v.is_zero():
        return -(1 << 60)
    m, e = v.man_exp()
    return int(e) + int(m.bit_length())


def _magnitude(b: Arb) -> int:
    """Bits of ``|b|`` (upper bound) for a finite ball, 0 otherwise."""
    if b is None or not b.is_finite():
        return 0
    return _log2_upper(b.abs_upper())


_last_target: tuple[object, int] = (None, 0)  # (eps, t) of the last call: programs reuse one ε


def _target_bits(eps: object) -> int:
    """The least ``t`` with ``2^-t ≤ eps`` for a positive rational ``eps``."""
    global _last_target
    last_eps, last_t = _last_target  # one tuple: consistent even if another thread replaces it
    if eps is last_eps:
        return last_t
    if type(eps) is not Fraction or eps.numerator <= 0:  # the common case skips the checks
        if isinstance(eps, float):
            raise InputError(f"eps: floats are not accepted (got {eps!r}); use Fraction('...')",
                             field="eps", allowed="positive int or Fraction")
        if isinstance(eps, bool) or not isinstance(eps, (int, Fraction)):
            raise InputError(f"eps must be a positive rational, got {type(eps).__name__}",
                             field="eps", allowed="positive int or Fraction")
        if eps <= 0:
            raise InputError(f"eps must be positive, got {eps}", field="eps",
                             allowed="positive int or Fraction")
    assert isinstance(eps, (int, Fraction))
    # least t with 2^t ≥ 1/eps = big/small; it is t0 or t0 + 1 (bit lengths bracket the ratio)
    small, big = eps.numerator, eps.denominator
    t = big.bit_length() - small.bit_length()
    fits = (small << t >= big) if t >= 0 else (small >= big << -t)
    if not fits:
        t += 1
    _last_target = (eps, t)
    return t


def _dyadic(num: int, k: int) -> Fraction:
    """``num / 2^k`` as a Fraction without a big gcd (the only common factors are twos)."""
    if num & 1:  # odd (arb mantissas are; rounded ones half the time): already in lowest terms
        return _coprime(num, 1 << k) if k >= 0 else _coprime(num << -k, 1)
    if num == 0:
        return _coprime(0, 1)
    tz = (num & -num).bit_length() - 1
    if k <= tz:
        return _coprime(num >> k if k >= 0 else num << -k, 1)
    return _coprime(num >> tz, 1 << (k - tz))


def _coprime_fallback(num: int, den: int) -> Fraction:
    return Fraction(num, den)


def _coprime_slots(num: int, den: int) -> Fraction:
    # Python 3.11's Fraction is two slots; the public constructor (even with _normalize=False)
    # spends ~0.8 µs on type checks, this ~0.2 µs.  Checked below against the public one.
    f: Any = object.__new__(Fraction)
    f._numerator = num
    f._denominator = den
    return cast(Fraction, f)


def _pick_coprime() -> Callable[[int, int], Fraction]:
    """Fraction's gcd on a 30,000-bit dyadic costs a millisecond; numerator and denominator are
    coprime by construction, so build it without one (3.12+: ``_from_coprime_ints``)."""
    fn = getattr(Fraction, "_from_coprime_ints", None)
    if fn is not None:
        return cast(Callable[[int, int], Fraction], fn)
    try:
        q = _coprime_slots(-3, 4)
        if q == Fraction(-3, 4) and hash(q) == hash(Fraction(-3, 4)) and str(q) == "-3/4":
            return _coprime_slots
    except (AttributeError, TypeError):  # pragma: no cover - a Fraction with other slots
        pass
    return _coprime_fallback  # pragma: no cover


_coprime: Final = _pick_coprime()


#: A midpoint with at most this many bits beyond the 2^-t grid is returned as it is (its odd
#: mantissa needs no normalisation); a longer one is rounded to the grid.
_GRID_SLACK_BITS: Final = 64


def _grid_point(b: Arb, t: int) -> tuple[int, int]:
    """``(num, k)`` with ``num / 2^k`` within ``2^-(t+1)`` of the midpoint of ``b``, so within
    ``rad(b) + 2^-(t+1)`` of every point of ``b``: the midpoint itself when it has at most
    ``t + 64`` bits after the binary point (the usual case after a predicted pass), otherwise the
    midpoint rounded to the nearest multiple of ``2^-t`` (``k = t``), so that a ball from a much
    more precise pass does not make the rational needlessly long."""
    m, ex = b.mid().man_exp()
    num, e = int(m), int(ex)
    s = -t - e  # bits beyond the grid
    if s > num.bit_length() + 1:
        return 0, t  # |midpoint| < 2^-(t+1): 0 is within 2^-(t+1) (exp(-2e45): no 10^45-bit shift)
    if s > _GRID_SLACK_BITS:
        return (num + (1 << (s - 1))) >> s, t  # round half up: error ≤ 2^(s-1)·2^e = 2^-(t+1)
    return num, -e


def _round_dyadic(b: Arb, t: int) -> Fraction:
    """:func:`_grid_point` as a Fraction."""
    num, k = _grid_point(b, t)
    return _dyadic(num, k)


def grid_approx(x: Real, t: int) -> tuple[int, int]:
    """``(num, k)`` with ``|x − num/2^k| ≤ 2^-t`` for a non-exact ``x`` (the value
    :meth:`Real.approx` returns, before it becomes a Fraction)."""
    return _grid_point(x._enclose(t + 1), t)


# -- failure diagnosis ------------------------------------------------------------------------

def _args(n: Real) -> tuple[Arb, ...]:
    if n._kind == _UN:
        return (n._a._ball,)  # type: ignore[union-attr]
    if n._kind == _BIN:
        return (n._a._ball, n._b._ball)  # type: ignore[union-attr]
    return ()


def _culprit(order: list[Real]) -> Real | None:
    """The first node whose ball is not finite although its arguments are."""
    for n in order:
        b = n._ball
        if b is not None and not b.is_finite() and all(a.is_finite() for a in _args(n)):
            return n
    return None


# op -> (predicate "argument certainly outside the domain", description of the domain)
_DOMAIN: Final[dict[str, tuple[Callable[..., bool], str]]] = {
    "sqrt": (lambda a: bool(a < 0), "argument ≥ 0"),
    "log": (lambda a: bool(a <= 0), "argument > 0"),
    "asin": (lambda a: bool(a > 1 or a < -1), "argument in [-1, 1]"),
    "acos": (lambda a: bool(a > 1 or a < -1), "argument in [-1, 1]"),
    "atanh": (lambda a: bool(a >= 1 or a <= -1), "argument in (-1, 1)"),
    "root": (lambda a: bool(a < 0), "base ≥ 0 for a non-integer exponent"),
    "pow": (lambda a, b: bool(a <= 0), "base > 0 for a real exponent"),
}


def _check_certain_domain(order: list[Real]) -> None:
    n = _culprit(order)
    if n is not None and n._op in _DOMAIN:
        pred, allowed = _DOMAIN[n._op]
        if pred(*_args(n)):
            raise DomainError(f"{n._op}: {_expr_str(n, 4)} is outside the domain "
                              f"({allowed} is violated)", field=n._op, allowed=allowed)


def _fail(root: Real, order: list[Real], t: int) -> NoReturn:
    _check_certain_domain(order)
    n = _culprit(order)
    what = f"within the precision cap ({PRECISION_CAP_EXTRA_BITS} extra bits)"
    if n is not None and n._op in _DOMAIN:
        allowed = _DOMAIN[n._op][1]
        raise DomainError(f"{n._op}: cannot establish {allowed} for {_expr_str(n, 4)} {what}",
                          field=n._op, allowed=allowed)
    if n is not None and n._op in ("/", "pow_int"):
        raise PrecisionError(f"divisor of {_expr_str(n, 4)} cannot be separated from zero {what}",
                             field="divisor", allowed="a real apart from 0")
    if n is not None and n._op == "tan":
        raise PrecisionError(f"tan: argument of {_expr_str(n, 4)} cannot be separated from a pole "
                             f"{what}", field="tan", allowed="argument apart from π/2 + kπ")
    if n is not None and n._op == "atan2":
        raise PrecisionError(f"atan2: {_expr_str(n, 4)} cannot be separated from the origin or the "
                             f"negative x-axis (branch cut) {what}", field="atan2",
                             allowed="a point apart from the branch cut, or exact rationals")
    raise PrecisionError(f"{_expr_str(root, 4)} could not be evaluated to 2^-{t} {what}",
                         field="precision", allowed="an expression whose value is evaluable")


# -- printing ---------------------------------------------------------------------------------

_INFIX: Final = {"+", "-", "*", "/"}


def _expr_str(n: Real, depth: int) -> str:
    s = _expr_str_rec(n, depth)
    return s if len(s) <= _SINGLE_LINE_LIMIT else s[: _SINGLE_LINE_LIMIT - 1] + "…"


#: Rationals of at most this many bits (numerator and denominator) are shown exactly in messages.
_EXACT_TEXT_BITS: Final = 160


def _q_text(q: Fraction) -> str:
    """``str(q)`` for messages when short (up to 48 digits each side); otherwise 10 significant
    digits, truncated toward zero, and the size (a one-line error, and str() of a
    >4,300-digit int raises)."""
    num, den = q.numerator, q.denominator
    bits = max(abs(num).bit_length(), den.bit_length())
    if bits <= _EXACT_TEXT_BITS:
        return str(q)
    n = abs(num)

    def lead(e: int) -> int:  # ⌊|q| · 10^(9−e)⌋, in integers
        k = 9 - e
        return n * int(10 ** k) // den if k >= 0 else n // (den * int(10 ** -k))

    e10 = (n.bit_length() - den.bit_length()) * 30103 // 100000  # ≈ log10|q|, off by ≤ 1
    m = lead(e10)
    while m >= 10 ** 10 or m < 10 ** 9:  # q ≠ 0 (a zero is short): one or two steps
        e10 += 1 if m >= 10 ** 10 else -1
        m = lead(e10)
    digits = str(m)
    sign = "-" if num < 0 else ""
    return f"{sign}{digits[0]}.{digits[1:]}e{e10:+d} (a rational of {bits} bits)"


def _expr_str_rec(n: Real, depth: int) -> str:
    if n._kind == _EXACT:
        assert n._q is not None
        return _q_text(n._q)
    if n._kind == _CONST:
        return n._op
    if depth <= 0:
        return "…"
    a = _expr_str_rec(n._a, depth - 1)  # type: ignore[arg-type]
    if n._kind == _UN:
        if n._op == "neg":
            return f"-({a})"
        return f"{n._op}({a})"
    b = _expr_str_rec(n._b, depth - 1)  # type: ignore[arg-type]
    if n._op in _INFIX:
        return f"({a} {n._op} {b})"
    return f"{n._op}({a}, {b})"


# -- ball-level functions with roscert semantics ----------------------------------------------

def polar_angle_ball(y: Arb, x: Arb) -> Arb:
    """ROSCoq's ``polarTheta`` on balls: ``atan2(y, x)`` in ``[−π, π]`` with ``(0, 0) ↦ π/2`` and
    the negative x-axis ``↦ π``.  Returns a NaN ball where the balls straddle a discontinuity
    (the origin, or ``y ∋ 0`` with ``x`` not certainly positive)."""
    if x > 0 or y > 0 or y < 0:
        return arb.atan2(y, x)  # continuous there: arb's enclosure is valid
    if y.is_zero():
        if x.is_zero():
            return arb.pi() / 2
        if x < 0:
            return arb.pi()
    return arb.nan()


# -- operations -------------------------------------------------------------------------------

# C-level callables, no Python frame per node and pass (the fixed cost of an approx).
_add: Final[Callable[[Arb, Arb], Arb]] = operator.add
_sub: Final[Callable[[Arb, Arb], Arb]] = operator.sub
_mul: Final[Callable[[Arb, Arb], Arb]] = operator.mul
_div: Final[Callable[[Arb, Arb], Arb]] = operator.truediv
_neg: Final[Callable[[Arb], Arb]] = operator.neg
_abs: Final[Callable[[Arb], Arb]] = operator.abs
_min: Final[Callable[[Arb, Arb], Arb]] = arb.min
_max: Final[Callable[[Arb, Arb], Arb]] = arb.max
_pow: Final[Callable[[Arb, Arb], Arb]] = operator.pow


def _q_of(v: object, field: str) -> Fraction | None:
    """The exact value of an operand, or None for a non-exact Real, without building a leaf
    for a Fraction (exact operations fold before any node is needed)."""
    tv = type(v)
    if tv is Real:
        return v._q  # type: ignore[attr-defined, no-any-return]
    if tv is Fraction:
        return v  # type: ignore[return-value]
    return coerce(v, field)._q


def _int_pair(qa: Fraction, qb: Fraction) -> tuple[int, int] | None:
    """Both numerators when both are integers (Fraction arithmetic's gcds and dispatch cost
    ~1 µs; programs on integer targets fold ``x·x + y·y`` in plain ints)."""
    if qa.denominator == 1 and qb.denominator == 1:
        return qa.numerator, qb.numerator
    return None


def _qdiv(qa: Fraction, qb: Fraction) -> Fraction:
    """``qa / qb`` (``qb ≠ 0``); integers through the one-gcd constructor."""
    ij = _int_pair(qa, qb)
    if ij is None:
        return qa / qb
    i, j = ij
    if j == 1 or j == -1:
        return _coprime(i * j, 1)
    return Fraction(i, j)


def add(a: Operand, b: Operand) -> Real:
    """``a + b``."""
    # _q_of and _int_pair inlined (the hot path of exact folds: x·x + y·y on a rational target)
    qa: Fraction | None
    qb: Fraction | None
    if type(a) is Real:
        qa = a._q
    elif type(a) is Fraction:
        qa = a
    else:
        qa = _q_of(a, "a")
    if type(b) is Real:
        qb = b._q
    elif type(b) is Fraction:
        qb = b
    else:
        qb = _q_of(b, "b")
    if qa is not None:
        if qb is not None:
            if qa.denominator == 1 and qb.denominator == 1:
                return _int_leaf(qa.numerator + qb.numerator)
            return _exact(qa + qb)
        if qa.numerator == 0:
            return coerce(b, "b")
    elif qb is not None and qb.numerator == 0:
        return coerce(a, "a")
    return _binary("+", _add, coerce(a, "a"), coerce(b, "b"))


def sub(a: Operand, b: Operand) -> Real:
    """``a − b``."""
    qa, qb = _q_of(a, "a"), _q_of(b, "b")
    if qa is not None and qb is not None:
        ij = _int_pair(qa, qb)
        return _exact(qa - qb if ij is None else _coprime(ij[0] - ij[1], 1))
    if qb == 0:
        return coerce(a, "a")
    return _binary("-", _sub, coerce(a, "a"), coerce(b, "b"))


def mul(a: Operand, b: Operand) -> Real:
    """``a · b``."""
    # as in add
    qa: Fraction | None
    qb: Fraction | None
    if type(a) is Real:
        qa = a._q
    elif type(a) is Fraction:
        qa = a
    else:
        qa = _q_of(a, "a")
    if type(b) is Real:
        qb = b._q
    elif type(b) is Fraction:
        qb = b
    else:
        qb = _q_of(b, "b")
    if qa is not None:
        if qb is not None:
            if qa.denominator == 1 and qb.denominator == 1:
                return _int_leaf(qa.numerator * qb.numerator)
            return _exact(qa * qb)
        if qa.numerator == 1 and qa.denominator == 1:
            return coerce(b, "b")
    elif qb is not None and qb.numerator == 1 and qb.denominator == 1:
        return coerce(a, "a")
    return _binary("*", _mul, coerce(a, "a"), coerce(b, "b"))


def div(a: Operand, b: Operand) -> Real:
    """``a / b``; ``b`` must be apart from zero (CoRN's ``CRinvT`` needs an apartness witness):
    an exact zero raises ``DomainError``, a real that cannot be separated from zero within the
    precision cap raises ``PrecisionError`` when evaluated."""
    qa, qb = _q_of(a, "a"), _q_of(b, "b")
    if qb is not None:
        if qb.numerator == 0:
            raise DomainError(f"division of {_expr_str(coerce(a, 'a'), 4)} by exact zero",
                              field="divisor", allowed="a real apart from 0")
        if qa is not None:
            return _exact(_qdiv(qa, qb))
        if qb == 1:
            return coerce(a, "a")
        n = qb.numerator
        if n & (n - 1) == 0 or -n & (-n - 1) == 0:
            # 1/qb is dyadic (x / (1/10) = x · 10): an exact factor, one rounding fewer
            inv = _coprime(qb.denominator, n) if n > 0 else _coprime(-qb.denominator, -n)
            return _binary("*", _mul, coerce(a, "a"), _exact(inv))
    return _binary("/", _div, coerce(a, "a"), coerce(b, "b"))


def neg(a: Operand) -> Real:
    """``−a``."""
    x = coerce(a, "a")
    if x._q is not None:
        return _exact(-x._q)
    return _unary("neg", _neg, x)


def rabs(a: Operand) -> Real:
    """``|a|``."""
    x = coerce(a, "a")
    if x._q is not None:
        return _exact(abs(x._q))
    return _unary("abs", _abs, x)


def rmin(a: Operand, b: Operand) -> Real:
    """``min(a, b)`` (a continuous function of both; no decision is made)."""
    x, y = coerce(a, "a"), coerce(b, "b")
    if x._q is not None and y._q is not None:
        return _exact(min(x._q, y._q))
    return _binary("min", _min, x, y)


def rmax(a: Operand, b: Operand) -> Real:
    """``max(a, b)`` (a continuous function of both; no decision is made)."""
    x, y = coerce(a, "a"), coerce(b, "b")
    if x._q is not None and y._q is not None:
        return _exact(max(x._q, y._q))
    return _binary("max", _max, x, y)


#: Bit i is set when i is a square modulo 64: rejects 82 % of non-squares with one shift.
_SQUARES_MOD_64: Final = sum(1 << r for r in {i * i % 64 for i in range(64)})


def _iroot(v: int, n: int) -> int | None:
    """The exact ``n``-th root of the integer ``v ≥ 0``, or None."""
    if n == 2:
        if not (_SQUARES_MOD_64 >> (v & 63)) & 1:
            return None
        f = fmpz(v)
        return int(f.isqrt()) if f.is_square() else None
    r = int(fmpz(v).root(n))
    return r if r ** n == v else None


def _exact_root(q: Fraction, n: int) -> Fraction | None:
    """The exact ``n``-th root of ``q ≥ 0`` when it is rational."""
    num = _iroot(q.numerator, n)
    if num is None:
        return None
    den = _iroot(q.denominator, n)
    if den is None:
        return None
    return _coprime(num, den)  # roots of coprime integers are coprime


def _pow_int(x: Real, n: int) -> Real:
    if x._q is not None:
        if x._q == 0 and n < 0:
            raise DomainError("0 raised to a negative power", field="base",
                              allowed="a real apart from 0 for a negative exponent")
        q = x._q
        if (abs(q.numerator) <= 1 and q.denominator == 1) or abs(n) * max(
                abs(q.numerator).bit_length(), q.denominator.bit_length()) <= MAX_PRECISION_BITS:
            return _exact(q ** n)
        # an exact power with more than MAX_PRECISION_BITS bits (10^10^10) would take hours and
        # gigabytes: keep it lazy, so it is approximated in arb (or fails with PrecisionError)
    if n == 1:
        return x
    if n == 0:
        return _exact(Fraction(1))

    def f(v: Arb) -> Arb:
        return v ** n
    return _unary("pow_int", f, x)


_MAX_ROOT_DEGREE: Final = 1 << 16


def _pow_rational(x: Real, e: Fraction) -> Real:
    """``x^(a/b)`` = ``(x^(1/b))^a`` for ``x ≥ 0`` (b > 1)."""
    a, b = e.numerator, e.denominator
    if x._q is not None:
        if x._q < 0:
            raise DomainError(f"{_q_text(x._q)} raised to the non-integer power {_q_text(e)}", field="base",
                              allowed="base ≥ 0 for a non-integer exponent")
        if x._q == 0:
            if a < 0:
                raise DomainError("0 raised to a negative power", field="base",
                                  allowed="a real apart from 0 for a negative exponent")
            return _exact(Fraction(0))
        r = _exact_root(x._q, b) if b <= _MAX_ROOT_DEGREE else None
        if r is not None:
            return _pow_int(_exact(r), a)  # size-guarded like any exact power
    if b > _MAX_ROOT_DEGREE:
        # flint takes a root's degree as a C long (x^(18e-122) raised OverflowError): a root of
        # huge degree is exp(e·log x), the real-exponent path (x > 0)
        return _binary("pow", _pow, x, _exact(e))

    def root(v: Arb) -> Arb:
        return v.root(b)
    base = _unary("root", root, x)
    return _pow_int(base, a) if a != 1 else base


def power(a: Operand, b: Operand) -> Real:
    """``a ** b``: integer exponents for any base (nonzero base if negative); rational exponents
    ``p/q`` for ``a ≥ 0``; a non-rational real exponent for ``a > 0`` (``exp(b·log a)``)."""
    x, y = coerce(a, "base"), coerce(b, "exponent")
    if y._q is not None:
        if y._q.denominator == 1:
            return _pow_int(x, y._q.numerator)
        return _pow_rational(x, y._q)
    if x._q is not None and x._q <= 0:
        raise DomainError(f"{_q_text(x._q)} raised to a real power", field="base",
                          allowed="base > 0 for a real exponent")
    return _binary("pow", _pow, x, y)


def sqrt(a: Operand) -> Real:
    """``√a`` for ``a ≥ 0`` (exact for rational squares)."""
    x = coerce(a, "sqrt")
    if x._q is not None:
        if x._q.numerator < 0:
            raise DomainError(f"sqrt of the negative number {_q_text(x._q)}", field="sqrt",
                              allowed="argument ≥ 0")
        r = _exact_root(x._q, 2)
        if r is not None:
            return _exact(r)
    return _unary("sqrt", arb.sqrt, x)


def exp(a: Operand) -> Real:
    """``e^a``."""
    x = coerce(a, "exp")
    if x._q == 0:
        return _exact(Fraction(1))
    return _unary("exp", arb.exp, x)


def log(a: Operand) -> Real:
    """Natural logarithm, ``a > 0``."""
    x = coerce(a, "log")
    if x._q is not None:
        if x._q <= 0:
            raise DomainError(f"log of {_q_text(x._q)}", field="log", allowed="argument > 0")
        if x._q == 1:
            return _exact(Fraction(0))
    return _unary("log", arb.log, x)


def _odd(op: str, fn: Callable[[Arb], Arb], a: Operand) -> Real:
    """An odd function ``f`` with ``f(0) = 0`` exactly."""
    x = coerce(a, op)
    q = x._q
    if q is not None and q.numerator == 0:  # not q == 0: Fraction.__eq__ dispatches slowly
        return x
    return _unary(op, fn, x)


def sin(a: Operand) -> Real:
    """``sin a`` (radians)."""
    return _odd("sin", arb.sin, a)


def tan(a: Operand) -> Real:
    """``tan a`` (radians); the argument must be apart from the poles π/2 + kπ."""
    return _odd("tan", arb.tan, a)


def atan(a: Operand) -> Real:
    """``arctan a`` in (−π/2, π/2) radians."""
    return _odd("atan", arb.atan, a)


def sinh(a: Operand) -> Real:
    """``sinh a``."""
    return _odd("sinh", arb.sinh, a)


def tanh(a: Operand) -> Real:
    """``tanh a``."""
    return _odd("tanh", arb.tanh, a)


def asinh(a: Operand) -> Real:
    """``arsinh a``."""
    return _odd("asinh", arb.asinh, a)


def cos(a: Operand) -> Real:
    """``cos a`` (radians)."""
    x = coerce(a, "cos")
    if x._q == 0:
        return _exact(Fraction(1))
    return _unary("cos", arb.cos, x)


def cosh(a: Operand) -> Real:
    """``cosh a``."""
    x = coerce(a, "cosh")
    if x._q == 0:
        return _exact(Fraction(1))
    return _unary("cosh", arb.cosh, x)


def asin(a: Operand) -> Real:
    """``arcsin a`` in [−π/2, π/2] radians, ``a ∈ [−1, 1]``."""
    x = coerce(a, "asin")
    if x._q is not None:
        if abs(x._q) > 1:
            raise DomainError(f"asin of {_q_text(x._q)}", field="asin", allowed="argument in [-1, 1]")
        if x._q == 0:
            return x
    return _unary("asin", arb.asin, x)


def acos(a: Operand) -> Real:
    """``arccos a`` in [0, π] radians, ``a ∈ [−1, 1]``."""
    x = coerce(a, "acos")
    if x._q is not None:
        if abs(x._q) > 1:
            raise DomainError(f"acos of {_q_text(x._q)}", field="acos", allowed="argument in [-1, 1]")
        if x._q == 1:
            return _exact(Fraction(0))
    return _unary("acos", arb.acos, x)


def atanh(a: Operand) -> Real:
    """``artanh a``, ``a ∈ (−1, 1)``."""
    x = coerce(a, "atanh")
    if x._q is not None:
        if abs(x._q) >= 1:
            raise DomainError(f"atanh of {_q_text(x._q)}", field="atanh", allowed="argument in (-1, 1)")
        if x._q == 0:
            return x
    return _unary("atanh", arb.atanh, x)


pi: Final[Real] = _const("pi", arb.pi)
e: Final[Real] = _const("e", arb.const_e)


def _qsign_q(q: Fraction, a: Any) -> Any:
    """ROSCoq ``QSign``: ``−a`` if ``q < 0`` else ``a`` (so ``QSign(0, a) = a``)."""
    return -a if q.numerator < 0 else a


def atan2(y: Operand, x: Operand) -> Real:
    """The polar angle of ``(x, y)`` in ``[−π, π]`` radians with ROSCoq's ``polarTheta``
    semantics (spec §2.4, lemma ``Cart2PolarAngleRange``):

    * ``x = 0``: ``π · QSign(y, 1/2)`` — ``(0, y>0) ↦ π/2``, ``(0, y<0) ↦ −π/2``,
      **``(0, 0) ↦ π/2``** (arb's ``atan2(0, 0) = 0`` is *not* used);
    * else ``α = arctan(y/x)``; ``x < 0``: ``α + QSign(y, π)`` (so ``(x<0, 0) ↦ π``); else ``α``.

    On exact rationals the branches are taken exactly.  Otherwise the value is evaluated as a
    continuous function away from the origin and the negative x-axis; a point that cannot be
    separated from them within the precision cap raises ``PrecisionError``.
    """
    # a rational target (ROSCoq's Cart2D ℚ) is the hot path: no _q_of calls for Fractions
    qy = y if type(y) is Fraction else _q_of(y, "y")
    qx = x if type(x) is Fraction else _q_of(x, "x")
    if qx is not None and qy is not None:
        if qx.numerator == 0:
            return mul(pi, _qsign_q(qy, Fraction(1, 2)))
        alpha = atan(_qdiv(qy, qx))
        if qx.numerator < 0:
            return add(alpha, _qsign_q(qy, pi))
        return alpha
    return _binary("atan2", polar_angle_ball, coerce(y, "y"), coerce(x, "x"))
