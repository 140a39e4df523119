"""TRUSTED (``docs/trusted-base.md``) — arb balls for the inputs of a region sub-box, where a
side of the box may be open.

Region branch-and-bound (design §3a) splits a box where the program branches, e.g. on the sign of
the target's ``y`` (ROSCoq ``polarθSign = QSign(y, 1)``, so ``y = 0`` goes with ``y > 0``). The
lower part is then ``[lo, 0)``: a closed ball ``[lo, 0]`` cannot say ``y < 0``, and no finite
refinement would. :class:`BoxField` is :class:`~roscert.reals.BallField` plus the knowledge of
which input balls stand for intervals open at their upper end.

Review notes
------------
* Each input ball is registered with the exact interval it stands for (``lo``, ``hi``, whether
  ``hi`` is excluded); the ball must contain that interval (:meth:`BoxField.input` makes it).
  The knowledge is attached to the ball *object* (identity): values computed from inputs are
  ordinary closed balls, so every operation but the decisions below is plain ``BallField``
  (sound: a closed ball contains the interval's values).
* Decisions on an input use its exact interval (an enclosing ball's rounded radius could make
  ``[0, 1]`` look like it straddles 0): certainly negative iff ``hi < 0`` or ``hi = 0``
  excluded; certainly non-negative iff ``lo ≥ 0``.
* ``atan2`` is ROSCoq's ``polarTheta``: for ``x < 0`` it is ``atan(y/x) + QSign(y, π)``. Where
  ``BallField`` gives up (``y`` touching 0, ``x`` not positive) two cases are continuous on the
  box and evaluated by that formula: ``x < 0`` with ``y ≥ 0`` (``+π``; the negative x-axis maps
  to ``π``), and ``x < 0`` with ``y`` certainly negative (``−π``). The formula holds at every
  point of the box, so its ball evaluation encloses the function there.
"""

from __future__ import annotations

from fractions import Fraction

from flint import arb

from roscert.errors import BranchUndecided, InputError
from roscert.reals import Arb, BallField

__all__ = ["BoxField"]


class BoxField(BallField):
    """:class:`~roscert.reals.BallField` at ``prec`` bits that knows the exact interval behind
    each input ball made by :meth:`input` (see the module notes): pass those very ball objects
    to the program."""

    __slots__ = ("_inputs",)

    def __init__(self, prec: int = 128) -> None:
        super().__init__(prec)
        self._inputs: list[tuple[Arb, Fraction, Fraction, bool]] = []

    def input(self, lo: Fraction, hi: Fraction, hi_open: bool = False) -> Arb:
        """A ball for the input interval ``[lo, hi]`` (``[lo, hi)`` if ``hi_open``), registered."""
        lo, hi = Fraction(lo), Fraction(hi)
        if lo > hi or (hi_open and lo == hi):
            raise InputError(f"empty input interval [{lo}, {hi}{')' if hi_open else ']'}",
                             field="input", allowed="lo <= hi (lo < hi if open)")
        b: Arb = self.const(lo)
        if hi != lo:
            b = b.union(self.const(hi))
        self._inputs.append((b, lo, hi, hi_open))
        return b

    def _known(self, a: Arb) -> tuple[Fraction, Fraction, bool] | None:
        for b, lo, hi, op in self._inputs:
            if a is b:
                return lo, hi, op
        return None

    def _negative(self, a: Arb) -> bool:
        """Certainly ``< 0``."""
        k = self._known(a)
        if k is not None:
            return k[1] < 0 or (k[1] == 0 and k[2])
        return bool(a < 0)

    def _nonnegative(self, a: Arb) -> bool:
        """Certainly ``≥ 0``."""
        k = self._known(a)
        if k is not None:
            return k[0] >= 0
        return bool(a >= 0)

    def is_negative(self, a: Arb) -> bool:
        if self._negative(a):
            return True
        if self._nonnegative(a):
            return False
        return super().is_negative(a)

    def sign(self, a: Arb) -> int:
        if self._negative(a):
            return -1
        k = self._known(a)
        if k is not None and k[0] > 0:
            return 1
        return super().sign(a)

    def atan2(self, y: Arb, x: Arb) -> Arb:
        try:
            return super().atan2(y, x)
        except BranchUndecided:
            if not x < 0:
                raise
            if self._nonnegative(y):
                return self._at(lambda: (y / x).atan() + arb.pi())
            if self._negative(y):
                return self._at(lambda: (y / x).atan() - arb.pi())
            raise

    def __repr__(self) -> str:
        return f"BoxField({self.prec}, inputs={len(self._inputs)})"
