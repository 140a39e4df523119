"""KERNEL (TRUSTED) — running a handler on a *set* of inputs: exact rational intervals whose comparisons
are decided or reported, and the exploration that turns one run on a box into a sound cover.

Review notes
------------
* :class:`Ivl` is a closed-or-half-open interval of exact rationals. Arithmetic (``+ − · /``,
  ``abs``, negation, with ints, Fractions or other ``Ivl``) returns the *closed* interval hull of
  every result (exact rationals, no rounding; closing only widens). Division by an interval
  that may contain 0 is refused. ``bool()``, ``float()``, ``int()``, hashing are refused: a
  handler cannot look at an interval except through comparisons.
* A comparison whose answer is the same for every point of the operands returns that answer.
  Otherwise it asks the running :class:`_Explorer`, which either **splits** the box (the
  comparison is of the root reading against an exact rational ``c``: the box is cut at ``c`` into
  the part where it is true and the part where it is false, with the right open ends, so each part
  decides it) or, for a comparison of derived values, **bisects** the box while it is wider than
  ``min_width``, and below that **forks**: the handler is re-run once with the comparison forced
  true and once forced false. A forced answer is an over-approximation: every concrete input of
  the box takes one of the two answers, and on each path every value is an interval hull.
* :func:`cover` returns, for a box ``R``, a list of ``(sub-box, result)`` whose sub-boxes cover
  ``R`` and where each ``result`` (computed by the callback on the sub-box, its comparisons
  answered as above) contains the concrete result of every input of the sub-box on at least one
  of the listed paths of that sub-box. This is the only property the closed-loop rule uses.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert.errors import VerificationError

__all__ = ["Ivl", "cover", "hull_of"]

Q = Fraction
_ACTIVE: list[_Explorer] = []


class _Split(Exception):
    def __init__(self, at: Fraction, left_has: bool) -> None:
        self.at, self.left_has = at, left_has


class _Fork(Exception):
    pass


def _point(v: Any) -> Ivl:
    if isinstance(v, Ivl):
        return v
    if isinstance(v, bool) or not isinstance(v, int | Fraction):
        raise VerificationError(f"a handler mixed an interval with {type(v).__name__} {v!r}",
                                field="handler", allowed="int, fractions.Fraction")
    q = Q(v)
    return Ivl(q, q)


@dataclass(frozen=True, slots=True, eq=False)
class Ivl:
    """Every rational between ``lo`` and ``hi`` (``lo_open``/``hi_open`` exclude an end)."""

    lo: Fraction
    hi: Fraction
    lo_open: bool = False
    hi_open: bool = False

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (f"{'(' if self.lo_open else '['}{self.lo}, {self.hi}"
                f"{')' if self.hi_open else ']'}")

    # -- arithmetic: closed hulls ----------------------------------------------------------
    def __add__(self, o: Any) -> Ivl:
        b = _point(o)
        return Ivl(self.lo + b.lo, self.hi + b.hi)

    __radd__ = __add__

    def __neg__(self) -> Ivl:
        return Ivl(-self.hi, -self.lo)

    def __pos__(self) -> Ivl:
        return self

    def __sub__(self, o: Any) -> Ivl:
        return self + (-_point(o))

    def __rsub__(self, o: Any) -> Ivl:
        return _point(o) + (-self)

    def __mul__(self, o: Any) -> Ivl:
        b = _point(o)
        ps = (self.lo * b.lo, self.lo * b.hi, self.hi * b.lo, self.hi * b.hi)
        return Ivl(min(ps), max(ps))

    __rmul__ = __mul__

    def __truediv__(self, o: Any) -> Ivl:
        b = _point(o)
        if b.lo <= 0 <= b.hi:
            raise VerificationError(f"a handler divides by {b}, which may be 0",
                                    field="handler", allowed="divisors away from 0")
        return self * Ivl(1 / b.hi, 1 / b.lo)

    def __rtruediv__(self, o: Any) -> Ivl:
        return _point(o) / self

    def __abs__(self) -> Ivl:
        if self.lo >= 0:
            return Ivl(self.lo, self.hi)
        if self.hi <= 0:
            return Ivl(-self.hi, -self.lo)
        return Ivl(Q(0), max(-self.lo, self.hi))

    # -- comparisons: decided, or the explorer decides how to cut ---------------------------
    def __lt__(self, o: Any) -> bool:
        return _lt(self, _point(o), strict=True, src=(self, o))

    def __le__(self, o: Any) -> bool:
        return _lt(self, _point(o), strict=False, src=(self, o))

    def __gt__(self, o: Any) -> bool:
        return _lt(_point(o), self, strict=True, src=(o, self))

    def __ge__(self, o: Any) -> bool:
        return _lt(_point(o), self, strict=False, src=(o, self))

    def __eq__(self, o: object) -> bool:
        if not isinstance(o, Ivl | int | Fraction) or isinstance(o, bool):
            return False
        b = _point(o)
        return bool(self.le(b) and b.le(self))

    def le(self, b: Ivl) -> bool:
        return _lt(self, b, strict=False, src=(self, b))

    def __bool__(self) -> bool:
        raise VerificationError("a handler used an interval as a truth value", field="handler",
                                allowed="comparisons")

    def __float__(self) -> float:
        raise VerificationError("a handler converted an interval to a float", field="handler",
                                allowed="exact arithmetic (no floats in a proof)")

    def __int__(self) -> int:
        raise VerificationError("a handler converted an interval to an int", field="handler",
                                allowed="exact arithmetic")


def _lt(a: Ivl, b: Ivl, *, strict: bool, src: tuple[Any, Any]) -> bool:
    """``a < b`` (``strict``) or ``a <= b`` for every point pair, or the explorer's answer."""
    if strict:
        if a.hi < b.lo or (a.hi == b.lo and (a.hi_open or b.lo_open)):
            return True
        if a.lo >= b.hi:
            return False
    else:
        if a.hi <= b.lo:
            return True
        if a.lo > b.hi or (a.lo == b.hi and (a.lo_open or b.hi_open)):
            return False
    if not _ACTIVE:
        raise VerificationError("an interval comparison is undecided outside an exploration",
                                field="handler", allowed="roscert.verify's closed-loop rule")
    return _ACTIVE[-1].undecided(src, strict)


class _Explorer:
    def __init__(self, root: Ivl, forced: list[bool], may_bisect: bool) -> None:
        self.root, self.forced, self.may_bisect = root, forced, may_bisect
        self.i = 0

    def undecided(self, src: tuple[Any, Any], strict: bool) -> bool:
        a, b = src
        # root < c, root <= c: true on the left part; c < root, c <= root: true on the right.
        if a is self.root and not isinstance(b, Ivl):
            # root < c: left [lo, c) true; root <= c: left [lo, c] true
            raise _Split(Q(b), left_has=not strict)
        if b is self.root and not isinstance(a, Ivl):
            # c < root: right (c, hi] true -> left [lo, c]; c <= root: right [c, hi] -> left [lo, c)
            raise _Split(Q(a), left_has=strict)
        if self.i < len(self.forced):
            v = self.forced[self.i]
            self.i += 1
            return v
        if self.may_bisect:
            raise _Split(self.root.lo + (self.root.hi - self.root.lo) / 2, left_has=True)
        raise _Fork


def _cut(box: Ivl, at: Fraction, left_has: bool) -> tuple[Ivl, Ivl]:
    left = Ivl(box.lo, at, box.lo_open, not left_has)
    right = Ivl(at, box.hi, left_has, box.hi_open)
    return left, right


def _nonempty(b: Ivl) -> bool:
    return b.lo < b.hi or (b.lo == b.hi and not b.lo_open and not b.hi_open)


def cover(box: Ivl, run: Callable[[Ivl], Any], *, min_width: Fraction, max_boxes: int = 256,
          max_paths: int = 64) -> list[tuple[Ivl, Any]]:
    """``run`` on sub-boxes covering ``box`` (module notes): ``[(sub_box, result), …]``, one
    entry per explored path (several for one sub-box when it forked)."""
    out: list[tuple[Ivl, Any]] = []
    work = [box]
    boxes = 0
    while work:
        b = work.pop()
        boxes += 1
        if boxes > max_boxes:
            raise VerificationError(f"the handler's branches split one reading set into more "
                                    f"than {max_boxes} boxes", field="max_boxes",
                                    allowed="a handler with fewer branch points")
        may_bisect = b.hi - b.lo > min_width
        paths: list[list[bool]] = [[]]
        done: list[tuple[Ivl, Any]] = []
        split: tuple[Fraction, bool] | None = None
        while paths:
            forced = paths.pop()
            ex = _Explorer(b, forced, may_bisect)
            _ACTIVE.append(ex)
            try:
                res = run(b)
            except _Split as s:
                split = (s.at, s.left_has)
                break
            except _Fork:
                if len(done) + len(paths) + 2 > max_paths:
                    raise VerificationError(f"the handler forks into more than {max_paths} "
                                            f"paths on one reading box", field="max_paths",
                                            allowed="fewer undecided comparisons") from None
                paths += [forced + [True], forced + [False]]
                continue
            finally:
                _ACTIVE.pop()
            done.append((b, res))
        if split is not None:
            at, left_has = split
            parts = [p for p in _cut(b, at, left_has) if _nonempty(p)]
            if len(parts) < 2 or any(p.lo == b.lo and p.hi == b.hi and p.lo_open == b.lo_open
                                     and p.hi_open == b.hi_open for p in parts):
                raise VerificationError(f"cannot split the reading box {b} at {at}",
                                        field="handler", allowed="comparisons inside the box")
            work += parts
            continue
        out += done
    return out


def hull_of(value: Any) -> tuple[Fraction, Fraction]:
    """Exact ``(lo, hi)`` of an :class:`Ivl` (closure) or of an exact rational."""
    if isinstance(value, Ivl):
        return value.lo, value.hi
    q = _point(value)
    return q.lo, q.hi
