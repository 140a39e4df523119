"""The train's physical model (spec §3, ``examples/train.v``): ``posX' = velX``."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction

from roscert.errors import SpecError
from roscert.loe import Violation
from roscert.physics._constraints import continuity_violations, derivative_violation
from roscert.physics._signal import PiecewisePolynomial


@dataclass(frozen=True)
class Train:
    """ROSCoq ``Train``: ``pos_x`` (``posX``, position of the centre, metres) and ``vel_x``
    (``velX``, m/s), continuous, with ``posX' = velX``, ``velX(0) = initialVel`` and
    ``posX(0) = initialPos``."""

    pos_x: PiecewisePolynomial
    vel_x: PiecewisePolynomial
    initial_pos: Fraction = Fraction(0)
    initial_vel: Fraction = Fraction(0)

    @classmethod
    def from_velocity(cls, vel_x: PiecewisePolynomial, initial_pos: Fraction = Fraction(0)
                      ) -> Train:
        """The train evolution driven by ``vel_x`` from ``initial_pos`` (exact integral)."""
        if not vel_x.is_continuous():
            raise SpecError(f"vel_x jumps at t = {vel_x.discontinuities()[0]}; physical "
                            f"quantities are continuous (TContR)", field="vel_x",
                            allowed="a continuous piecewise-polynomial signal")
        return cls(vel_x.integral(initial_pos), vel_x, initial_pos, vel_x(0))

    def left_end(self, half_width: Fraction) -> PiecewisePolynomial:
        """``lEndPos = posX − hwidth``."""
        return self.pos_x - PiecewisePolynomial.constant(half_width)

    def right_end(self, half_width: Fraction) -> PiecewisePolynomial:
        """``rEndPos = posX + hwidth``."""
        return self.pos_x + PiecewisePolynomial.constant(half_width)


def check_train_physics(tr: Train) -> list[Violation]:
    """Check continuity, the initial conditions and ``posX' = velX`` exactly."""
    out = continuity_violations((("pos_x", tr.pos_x), ("vel_x", tr.vel_x)))
    if tr.pos_x(0) != tr.initial_pos:
        out.append(Violation("Train.initial", (),
                             f"posX(0) = {tr.pos_x(0)}, must be initialPos = {tr.initial_pos}"))
    if tr.vel_x(0) != tr.initial_vel:
        out.append(Violation("Train.initial", (),
                             f"velX(0) = {tr.vel_x(0)}, must be initialVel = {tr.initial_vel}"))
    bad = derivative_violation("Train.posX'=velX", "posX", tr.pos_x, "velX", tr.vel_x)
    if bad is not None:
        out.append(bad)
    return out


@dataclass(frozen=True)
class TrainModel:
    """The train's physical model as a CPS declares it: actuated signal ``vel_x`` (starting at
    ``initial_vel``); :meth:`assemble` integrates it from ``initial_pos``."""

    initial_pos: Fraction = Fraction(0)
    initial_vel: Fraction = Fraction(0)

    def initial_signals(self) -> dict[str, Fraction]:
        return {"vel_x": self.initial_vel}

    def assemble(self, signals: Mapping[str, PiecewisePolynomial]) -> Train:
        return Train.from_velocity(signals["vel_x"], self.initial_pos)
