"""The computable real ``Real`` (CoRN's ``CR``) on arb balls.

A :class:`Real` is a node of an expression DAG whose leaves are exact rationals (``fmpq``) or
constants (π, e).  Asked for a precision ε it is evaluated at one working precision per pass, every
node once, bottom-up over a cached topological order; each node keeps the ball of the most precise
pass so far.  The working precision is raised adaptively (from the radius actually obtained) until
the root's ball has radius ≤ ε; its exact (dyadic) midpoint is then a rational within ε.  No floats.

Design notes (why):

* arb's ``arb(fmpq(1, 10))`` is *rounded*: rationals stay exact ``fmpq`` leaves and are enclosed
  at the pass's precision (dyadic ones exactly, once).
* Operations on exact rationals are folded exactly, so programs on rational inputs (ROSCoq's
  ``Cart2D ℚ`` targets) keep exact values as long as the mathematics allows.
* Errors, never hangs: a pass that yields a non-finite ball is diagnosed; a certain domain violation
  raises :class:`~roscert.errors.DomainError` at once, otherwise the precision is doubled up to a cap
  (:data:`PRECISION_CAP_EXTRA_BITS` beyond what the requested ε and the value's magnitude need) and
  then :class:`~roscert.errors.PrecisionError` (or ``DomainError`` for a domain that could not be
  established) names the offending sub-expression.
"""

from __future__ import annotations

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

#: Extra bits added on top of the estimated deficit when the precision is raised.
_GUARD_BITS: Final = 16
#: Precision of the first (magnitude- and loss-probing) pass for demanding requests.
_PROBE_BITS: Final = 64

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

    __slots__ = ("_kind", "_op", "_fn", "_a", "_b", "_q", "_fq", "_ball", "_prec", "_order",
                 "_mark")

    _kind: int
    _op: str
    _fn: Callable[..., Arb] | None
    _a: Real | None
    _b: Real | None
    _q: Fraction | None
    _fq: Any
    _ball: Arb
    _prec: int
    _order: list[Real] | None
    _mark: int

    def __new__(cls, value: Real | int | Fraction) -> Real:
        if isinstance(value, Real):
            return value
        q = _to_fraction(value, "value")
        assert q is not None
        return _exact(q)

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
            _run(self._topo(), prec_bits)
        return self._ball

    def approx(self, eps: Rational) -> Fraction:
        """A rational ``q`` with ``|self − q| ≤ eps`` (CoRN ``approximate``), guaranteed.

        ``eps`` is a positive ``int`` or ``Fraction``.  An exact value is returned as is.
        Raises ``PrecisionError``/``DomainError`` when the expression cannot be evaluated within
        the precision cap (see :data:`PRECISION_CAP_EXTRA_BITS`)."""
        t = _target_bits(eps)
        if self._q is not None:
            return self._q
        return _midpoint(self._enclose(t))

    def _topo(self) -> list[Real]:
        order = self._order
        if order is None:
            order = self._order = _topological(self)
        return order

    def _enclose(self, t: int, extra_cap: int = PRECISION_CAP_EXTRA_BITS) -> Arb:
        """A finite ball around the value with radius ≤ 2^-t (t may be negative)."""
        lim = _LIMITS.get(t)
        if lim is None:
            lim = _LIMITS[t] = arb((1, -t))
            if len(_LIMITS) > 256:
                _LIMITS.clear()
        b = self._ball
        if b is not None and b.rad() <= lim and b.is_finite():
            return b
        order = self._topo()
        if b is None:
            # small requests: try directly; large ones: a cheap probe pass measures magnitude and
            # accuracy loss, so that the next pass is (almost always) the last one
            _run(order, max(t + 32, 32) if t <= 192 else _PROBE_BITS)
            b = self._ball
            if b.rad() <= lim and b.is_finite():
                return b
        refinements = 0
        while True:
            p = self._prec
            cap = t + max(0, _magnitude(b)) + extra_cap
            if b.is_finite():
                deficit = _log2_upper(b.rad()) + t
                step = deficit + _GUARD_BITS
                if refinements:
                    step = max(step, p // 2)  # the estimate failed once: grow geometrically
            else:
                _check_certain_domain(order)
                step = max(p, 64)
            refinements += 1
            nxt = p + step
            if nxt > cap:
                if p >= cap:
                    _fail(self, order, t)
                nxt = cap
            _run(order, nxt)
            b = self._ball
            if b.rad() <= lim and b.is_finite():
                return b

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

def _blank() -> Real:
    r: Real = object.__new__(Real)
    r._fn = None
    r._a = None
    r._b = None
    r._q = None
    r._fq = None
    r._ball = None
    r._prec = _NEVER
    r._order = None
    r._mark = 0
    return r


def _init_exact(r: Real, q: Fraction) -> None:
    r._kind = _EXACT
    r._op = "q"
    r._fn = None
    r._a = None
    r._b = None
    r._q = q
    r._order = None
    r._mark = 0
    den = q.denominator
    if den & (den - 1) == 0:  # dyadic: arb holds it exactly, whatever the precision
        r._fq = None
        r._ball = arb(fmpz(q.numerator)) / (1 << (den.bit_length() - 1)) if den != 1 \
            else arb(fmpz(q.numerator))
        r._prec = _ALWAYS
    else:
        r._fq = fmpq(q.numerator, den)
        r._ball = None
        r._prec = _NEVER


def _exact(q: Fraction) -> Real:
    r: Real = object.__new__(Real)
    _init_exact(r, q)
    return r


def _const(op: str, fn: Callable[[], Arb]) -> Real:
    r = _blank()
    r._kind = _CONST
    r._op = op
    r._fn = fn
    return r


def _unary(op: str, fn: Callable[[Arb], Arb], a: Real) -> Real:
    r = _blank()
    r._kind = _UN
    r._op = op
    r._fn = fn
    r._a = a
    return r


def _binary(op: str, fn: Callable[[Arb, Arb], Arb], a: Real, b: Real) -> Real:
    r = _blank()
    r._kind = _BIN
    r._op = op
    r._fn = fn
    r._a = a
    r._b = b
    return r


def coerce(value: object, field: str = "value") -> Real:
    """``value`` as a :class:`Real` (int/Fraction/fmpq exactly); floats and others rejected."""
    if isinstance(value, Real):
        return value
    q = _to_fraction(value, field)
    assert q is not None
    return _exact(q)


# -- evaluation engine ------------------------------------------------------------------------

_epoch = [0]
_LIMITS: dict[int, Arb] = {}  # exact 2^-t balls, reused across requests of the same precision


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
                n._ball = arb(n._fq)
            else:
                n._ball = n._fn()  # type: ignore[misc]
            n._prec = p
    finally:
        ctx.prec = old


def _log2_upper(v: Arb) -> int:
    """An integer ``k`` with ``|v| < 2^k`` for an exact finite arb (a radius or bound);
    a very negative number for 0."""
    if v.is_zero():
        return -(1 << 60)
    m, e = v.mid().man_exp()
    return int(e) + int(m.bit_length())


def _magnitude(b: Arb) -> int:
    """Bits of ``|b|`` (upper bound) for a finite ball, 0 otherwise."""
    if b is None or not b.is_finite():
        return 0
    return _log2_upper(b.abs_upper())


def _target_bits(eps: object) -> int:
    """The least ``t`` with ``2^-t ≤ eps`` for a positive rational ``eps``."""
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
    return t if fits else t + 1


def _dyadic(num: int, k: int) -> Fraction:
    """``num / 2^k`` as a Fraction without a big gcd (the only common factors are twos)."""
    if num == 0:
        return Fraction(0)
    tz = (num & -num).bit_length() - 1
    if k <= tz:
        return Fraction(num >> k if k >= 0 else num << -k)
    num >>= tz
    k -= tz
    return _coprime(num, 1 << k)


def _coprime_fallback(num: int, den: int) -> Fraction:
    return Fraction(num, den)


# Fraction's gcd on a 30,000-bit dyadic costs a millisecond; numerator and denominator are
# coprime by construction, so use the constructor that skips it where Python has one.
_coprime: Callable[[int, int], Fraction] = getattr(Fraction, "_from_coprime_ints",
                                                   _coprime_fallback)
if _coprime is _coprime_fallback:
    _fraction_any: Any = Fraction  # Python 3.11's private keyword is not in the stubs
    try:
        _fraction_any(3, 4, _normalize=False)

        def _coprime_311(num: int, den: int) -> Fraction:
            return cast(Fraction, _fraction_any(num, den, _normalize=False))

        _coprime = _coprime_311
    except TypeError:  # pragma: no cover - neither private constructor exists
        pass


def _midpoint(b: Arb) -> Fraction:
    """The exact (dyadic) midpoint of ``b``; within rad(b) of every point of ``b``."""
    m, ex = b.mid().man_exp()
    return _dyadic(int(m), -int(ex))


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


def _expr_str_rec(n: Real, depth: int) -> str:
    if n._kind == _EXACT:
        return str(n._q)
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

def _add(a: Arb, b: Arb) -> Arb:
    return a + b


def _sub(a: Arb, b: Arb) -> Arb:
    return a - b


def _mul(a: Arb, b: Arb) -> Arb:
    return a * b


def _div(a: Arb, b: Arb) -> Arb:
    return a / b


def _neg(a: Arb) -> Arb:
    return -a


def _abs(a: Arb) -> Arb:
    return abs(a)


def _min(a: Arb, b: Arb) -> Arb:
    return a.min(b)


def _max(a: Arb, b: Arb) -> Arb:
    return a.max(b)


def _pow(a: Arb, b: Arb) -> Arb:
    return a ** b


def add(a: Operand, b: Operand) -> Real:
    """``a + b``."""
    x, y = coerce(a, "a"), coerce(b, "b")
    if x._q is not None:
        if y._q is not None:
            return _exact(x._q + y._q)
        if x._q == 0:
            return y
    elif y._q == 0:
        return x
    return _binary("+", _add, x, y)


def sub(a: Operand, b: Operand) -> Real:
    """``a − b``."""
    x, y = coerce(a, "a"), coerce(b, "b")
    if x._q is not None and y._q is not None:
        return _exact(x._q - y._q)
    if y._q == 0:
        return x
    return _binary("-", _sub, x, y)


def mul(a: Operand, b: Operand) -> Real:
    """``a · b``."""
    x, y = coerce(a, "a"), coerce(b, "b")
    if x._q is not None:
        if y._q is not None:
            return _exact(x._q * y._q)
        if x._q == 1:
            return y
    elif y._q == 1:
        return x
    return _binary("*", _mul, x, y)


def div(a: Operand, b: Operand) -> Real:
    """``a / b``; ``b`` must be apart from zero (CoRN's ``CRinvT`` needs an apartness witness):
    an exact zero raises ``DomainError``, a real that cannot be separated from zero within the
    precision cap raises ``PrecisionError`` when evaluated."""
    x, y = coerce(a, "a"), coerce(b, "b")
    if y._q is not None:
        if y._q == 0:
            raise DomainError(f"division of {_expr_str(x, 4)} by exact zero", field="divisor",
                              allowed="a real apart from 0")
        if x._q is not None:
            return _exact(x._q / y._q)
        if y._q == 1:
            return x
    return _binary("/", _div, x, y)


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


def _exact_root(q: Fraction, n: int) -> Fraction | None:
    """The exact ``n``-th root of ``q ≥ 0`` when it is rational."""
    def iroot(v: int) -> int | None:
        r = int(fmpz(v).root(n))
        return r if r ** n == v else None
    num, den = iroot(q.numerator), iroot(q.denominator)
    if num is None or den is None:
        return None
    return Fraction(num, den)


def _pow_int(x: Real, n: int) -> Real:
    if x._q is not None:
        if x._q == 0 and n < 0:
            raise DomainError("0 raised to a negative power", field="base",
                              allowed="a real apart from 0 for a negative exponent")
        return _exact(x._q ** n)
    if n == 1:
        return x
    if n == 0:
        return _exact(Fraction(1))

    def f(v: Arb) -> Arb:
        return v ** n
    return _unary("pow_int", f, x)


def _pow_rational(x: Real, e: Fraction) -> Real:
    """``x^(a/b)`` = ``(x^(1/b))^a`` for ``x ≥ 0`` (b > 1)."""
    a, b = e.numerator, e.denominator
    if x._q is not None:
        if x._q < 0:
            raise DomainError(f"{x._q} raised to the non-integer power {e}", field="base",
                              allowed="base ≥ 0 for a non-integer exponent")
        if x._q == 0:
            if a < 0:
                raise DomainError("0 raised to a negative power", field="base",
                                  allowed="a real apart from 0 for a negative exponent")
            return _exact(Fraction(0))
        r = _exact_root(x._q, b)
        if r is not None:
            return _exact(r ** a)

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
        raise DomainError(f"{x._q} raised to a real power", field="base",
                          allowed="base > 0 for a real exponent")
    return _binary("pow", _pow, x, y)


def sqrt(a: Operand) -> Real:
    """``√a`` for ``a ≥ 0`` (exact for rational squares)."""
    x = coerce(a, "sqrt")
    if x._q is not None:
        if x._q < 0:
            raise DomainError(f"sqrt of the negative number {x._q}", field="sqrt",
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
            raise DomainError(f"log of {x._q}", field="log", allowed="argument > 0")
        if x._q == 1:
            return _exact(Fraction(0))
    return _unary("log", arb.log, x)


def _odd(op: str, fn: Callable[[Arb], Arb], a: Operand) -> Real:
    """An odd function ``f`` with ``f(0) = 0`` exactly."""
    x = coerce(a, op)
    if x._q == 0:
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
            raise DomainError(f"asin of {x._q}", field="asin", allowed="argument in [-1, 1]")
        if x._q == 0:
            return x
    return _unary("asin", arb.asin, x)


def acos(a: Operand) -> Real:
    """``arccos a`` in [0, π] radians, ``a ∈ [−1, 1]``."""
    x = coerce(a, "acos")
    if x._q is not None:
        if abs(x._q) > 1:
            raise DomainError(f"acos of {x._q}", field="acos", allowed="argument in [-1, 1]")
        if x._q == 1:
            return _exact(Fraction(0))
    return _unary("acos", arb.acos, x)


def atanh(a: Operand) -> Real:
    """``artanh a``, ``a ∈ (−1, 1)``."""
    x = coerce(a, "atanh")
    if x._q is not None:
        if abs(x._q) >= 1:
            raise DomainError(f"atanh of {x._q}", field="atanh", allowed="argument in (-1, 1)")
        if x._q == 0:
            return x
    return _unary("atanh", arb.atanh, x)


pi: Final[Real] = _const("pi", arb.pi)
e: Final[Real] = _const("e", arb.const_e)


def _qsign_q(q: Fraction, a: Any) -> Any:
    """ROSCoq ``QSign``: ``−a`` if ``q < 0`` else ``a`` (so ``QSign(0, a) = a``)."""
    return -a if q < 0 else a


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
    yy, xx = coerce(y, "y"), coerce(x, "x")
    if xx._q is not None and yy._q is not None:
        if xx._q == 0:
            return mul(pi, _qsign_q(yy._q, Fraction(1, 2)))
        alpha = atan(_exact(yy._q / xx._q))
        if xx._q < 0:
            return add(alpha, _qsign_q(yy._q, pi))
        return alpha
    return _binary("atan2", polar_angle_ball, yy, xx)
