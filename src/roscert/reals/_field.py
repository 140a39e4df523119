"""Number types a generic handler or geometry routine can run on (design §6: "handlers are
generic over the number type").

* :data:`REALS` — exact computable reals (:class:`Real`); decisions are semi-decisions that
  separate the value from zero adaptively and raise ``PrecisionError`` when they cannot.
* :class:`BallField` — arb balls at a fixed precision (region certificates: one run covers a box
  of inputs); a decision the ball cannot settle raises :class:`BranchUndecided` so that
  branch-and-bound can split the box.

There is deliberately no float field here (floats never enter ``roscert.reals``).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from fractions import Fraction
from typing import Any, Final, Protocol, TypeVar

from flint import arb, ctx, fmpq

from roscert.errors import BranchUndecided, DomainError, InputError, PrecisionError
from roscert.reals import _real as R
from roscert.reals._approx import tapprox, tapprox_ball
from roscert.reals._real import Arb, Operand, Real, polar_angle_ball

T = TypeVar("T")

__all__ = ["REALS", "BallField", "Field", "RealField", "is_negative", "qsign"]


class Field(Protocol[T]):
    """The operations generic numeric code may use on a number type ``T``.

    Units are the caller's (metres, seconds, radians).  ``atan2(y, x)`` is ROSCoq's
    ``polarTheta`` (``(0, 0) ↦ π/2``, negative x-axis ``↦ π``).  ``sign``/``is_negative`` are the
    only decisions; they raise when the type cannot settle them (``PrecisionError`` for
    :data:`REALS`, :class:`BranchUndecided` for :class:`BallField`)."""

    name: str

    def const(self, q: int | Fraction) -> T:
        """The rational ``q`` as an element (enclosed, for balls)."""
        ...

    def add(self, a: T, b: T) -> T: ...

    def sub(self, a: T, b: T) -> T: ...

    def mul(self, a: T, b: T) -> T: ...

    def div(self, a: T, b: T) -> T: ...

    def neg(self, a: T) -> T: ...

    def abs(self, a: T) -> T: ...

    def sqrt(self, a: T) -> T: ...

    def sin(self, a: T) -> T: ...

    def cos(self, a: T) -> T: ...

    def atan2(self, y: T, x: T) -> T:
        """ROSCoq ``polarTheta(x, y)`` in ``[−π, π]`` radians."""
        ...

    def pi(self) -> T: ...

    def sign(self, a: T) -> int:
        """−1, 0 or 1."""
        ...

    def is_negative(self, a: T) -> bool:
        """``a < 0`` (ROSCoq's ``QSign`` test)."""
        ...

    def tapprox(self, r: T, den: int, eps: int | Fraction) -> T:
        """ROSCoq ``simpleApproximate`` (a set-valued enclosure for balls)."""
        ...


def _real_sign(x: Real) -> int:
    """Sign of a computable real: exact for rationals, otherwise the precision is raised until
    the ball excludes 0 (``PrecisionError`` beyond the cap: the value may be 0)."""
    q = x.exact_value
    if q is not None:
        return (q > 0) - (q < 0)
    p = R.EAGER_BITS
    b = x.ball(p)  # the enclosure made when x was built: often already decides
    while True:
        if b > 0:
            return 1
        if b < 0:
            return -1
        cap = R.PRECISION_CAP_EXTRA_BITS + max(0, R._magnitude(b))
        if p >= cap:
            raise PrecisionError(f"sign of {x}: cannot be separated from zero within the precision "
                                 f"cap ({cap} bits)", field="sign", allowed="a real apart from 0")
        p = min(2 * p, cap)
        b = x.ball(p)


class RealField:
    """The field of computable reals :class:`Real` (exact; ``const`` is lossless)."""

    name: str = "reals"

    def const(self, q: int | Fraction) -> Real:
        return R.coerce(q, "q")

    # the operations are the module functions themselves (one call fewer on a program's hot path)
    add = staticmethod(R.add)
    sub = staticmethod(R.sub)
    mul = staticmethod(R.mul)
    div = staticmethod(R.div)
    neg = staticmethod(R.neg)
    abs = staticmethod(R.rabs)
    sqrt = staticmethod(R.sqrt)
    sin = staticmethod(R.sin)
    cos = staticmethod(R.cos)
    atan2 = staticmethod(R.atan2)

    def pi(self) -> Real:
        return R.pi

    def sign(self, a: Real) -> int:
        return _real_sign(R.coerce(a, "a"))

    def is_negative(self, a: Real) -> bool:
        return is_negative(a)

    def tapprox(self, r: Real, den: int, eps: int | Fraction) -> Real:
        return Real(tapprox(r, den, eps))

    def __repr__(self) -> str:
        return "REALS"


#: The exact field of computable reals.
REALS: Final = RealField()


class BallField:
    """arb balls at working precision ``prec`` bits: every operation rounds outward, so a result
    ball contains every value the operation takes on the argument balls.  Decisions a ball cannot
    settle raise :class:`BranchUndecided` (region branch-and-bound then splits the box)."""

    __slots__ = ("prec", "name")

    def __init__(self, prec: int = 128) -> None:
        if isinstance(prec, bool) or not isinstance(prec, int) or prec < 8:
            raise InputError(f"prec must be an integer ≥ 8 bits, got {prec!r}", field="prec",
                             allowed="integer ≥ 8")
        self.prec = prec
        self.name = f"balls@{prec}"

    @contextmanager
    def context(self) -> Iterator[None]:
        """Set ``flint.ctx.prec`` to this field's precision, so that plain operators
        (``a + b`` on arbs) in generic code round at it."""
        old = ctx.prec
        ctx.prec = self.prec
        try:
            yield
        finally:
            ctx.prec = old

    def _at(self, fn: Any, *args: Any) -> Arb:
        old = ctx.prec
        ctx.prec = self.prec
        try:
            return fn(*args)
        finally:
            ctx.prec = old

    def const(self, q: int | Fraction) -> Arb:
        if isinstance(q, bool) or not isinstance(q, (int, Fraction)):
            R._reject_operand(q, "q")
        return self._at(lambda: arb(fmpq(q.numerator, q.denominator)))

    def ball(self, x: Operand) -> Arb:
        """An enclosure of a :class:`Real` (or rational) at this precision."""
        return R.coerce(x, "x").ball(self.prec)

    def add(self, a: Arb, b: Arb) -> Arb:
        return self._at(lambda: a + b)

    def sub(self, a: Arb, b: Arb) -> Arb:
        return self._at(lambda: a - b)

    def mul(self, a: Arb, b: Arb) -> Arb:
        return self._at(lambda: a * b)

    def div(self, a: Arb, b: Arb) -> Arb:
        if b.is_zero():
            raise DomainError("division by exact zero", field="divisor",
                              allowed="a ball apart from 0")
        if b.contains(0):
            raise BranchUndecided(f"divisor {b} contains 0", field="divisor",
                                  allowed="a ball apart from 0")
        return self._at(lambda: a / b)

    def neg(self, a: Arb) -> Arb:
        return self._at(a.__neg__)  # python-flint rounds even negation to ctx.prec

    def abs(self, a: Arb) -> Arb:
        return self._at(a.__abs__)

    def sqrt(self, a: Arb) -> Arb:
        if a < 0:
            raise DomainError(f"sqrt of the negative ball {a}", field="sqrt",
                              allowed="argument ≥ 0")
        if not a >= 0:
            raise BranchUndecided(f"sqrt: ball {a} straddles 0", field="sqrt",
                                  allowed="argument ≥ 0")
        return self._at(a.sqrt)

    def sin(self, a: Arb) -> Arb:
        return self._at(a.sin)

    def cos(self, a: Arb) -> Arb:
        return self._at(a.cos)

    def atan2(self, y: Arb, x: Arb) -> Arb:
        r = self._at(polar_angle_ball, y, x)
        if not r.is_finite():
            raise BranchUndecided(f"polar angle of ({x}, {y}): the box touches the origin or the "
                                  "negative x-axis", field="atan2",
                                  allowed="a box apart from the branch cut")
        return r

    def pi(self) -> Arb:
        return self._at(arb.pi)

    def sign(self, a: Arb) -> int:
        if a > 0:
            return 1
        if a < 0:
            return -1
        if a.is_zero():
            return 0
        raise BranchUndecided(f"sign of the ball {a} is undecided (it contains 0)", field="sign",
                              allowed="a ball apart from 0 or exactly 0")

    def is_negative(self, a: Arb) -> bool:
        if a < 0:
            return True
        if a >= 0:
            return False
        raise BranchUndecided(f"is the ball {a} negative? undecided (it straddles 0)",
                              field="sign", allowed="a ball not straddling 0")

    def tapprox(self, r: Arb, den: int, eps: int | Fraction) -> Arb:
        return self._at(tapprox_ball, r, den, eps)

    def __repr__(self) -> str:
        return f"BallField({self.prec})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, BallField) and other.prec == self.prec

    def __hash__(self) -> int:
        return hash(("BallField", self.prec))


def is_negative(q: Any) -> bool:
    """``q < 0`` for the sign argument of ``QSign``: exact on rationals (and exact Reals), by
    separation from zero on other Reals (``PrecisionError`` if impossible), by certainty on arb
    balls (``BranchUndecided`` for a ball straddling 0)."""
    if type(q) is Fraction:
        return q.numerator < 0  # the common case (ROSCoq's rational targets): no Real needed
    if isinstance(q, arb):
        if q < 0:
            return True
        if q >= 0:
            return False
        raise BranchUndecided(f"sign of the ball {q} is undecided", field="q",
                              allowed="a ball not straddling 0")
    x = R.coerce(q, "q")
    v = x.exact_value
    if v is not None:
        return v < 0
    return _real_sign(x) < 0


def qsign(q: Any, a: T) -> T:
    """ROSCoq ``QSign(q, a) = −a if q < 0 else a`` (so ``QSign(0, a) = a``), generic in ``a``.
    ``q`` is a rational in the spec; Reals and balls are accepted via :func:`is_negative`."""
    return -a if is_negative(q) else a  # type: ignore[operator]
