"""Parameters of the iCreate go-to-point CPS and the assumptions of its correctness proof
(spec §2.3 parameter list, §2.5 hypotheses). Default values are justified in
``docs/icreate-bounds.md``.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from fractions import Fraction
from typing import Any

from roscert.errors import AssumptionError, InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.inputs import exact_rational

Q = Fraction

MotorPrec = Callable[[Polar2D[Fraction]], Polar2D[Fraction]]
"""ROSCoq ``motorPrec : Polar2D ℚ → Polar2D ℚ≥0``: the actuation accuracy for a whole velocity
command; ``rad`` is ``ε_v`` (m/s), ``theta`` is ``ε_ω`` (rad/s)."""


@dataclass(frozen=True)
class AffineMotorPrec:
    """``motorPrec`` linear in the command's magnitudes (no constant term, so ``motorPrec0``:
    ``motorPrec(0, 0) = (0, 0)``):

    ``ε_v(v, ω) = lin_per_lin·|v| + lin_per_ang·|ω|`` (m/s) and
    ``ε_ω(v, ω) = ang_per_lin·|v| + ang_per_ang·|ω|`` (rad/s).

    :meth:`from_wheels` derives it from a differential drive whose two wheel speeds are each
    regulated to within a relative error ``rho``.
    """

    lin_per_lin: Fraction
    lin_per_ang: Fraction
    ang_per_lin: Fraction
    ang_per_ang: Fraction

    def __post_init__(self) -> None:
        for f in fields(self):
            v = exact_rational(getattr(self, f.name), f"motor_prec.{f.name}")
            if v < 0:
                raise InputError(f"motor_prec.{f.name} must be >= 0, got {v}",
                                 field=f"motor_prec.{f.name}", allowed="rational >= 0")
            object.__setattr__(self, f.name, v)

    @classmethod
    def from_wheels(cls, wheel_base: Fraction, rho: Fraction) -> AffineMotorPrec:
        """Wheel speeds ``v ∓ ω·b/2`` (``b`` = ``wheel_base``, metres), each within ``rho·|speed|``:
        ``|δv| ≤ rho·(|v| + |ω|·b/2)`` and ``|δω| ≤ (2·rho/b)·(|v| + |ω|·b/2)`` (exact for pure
        turns and pure drives, the only commands the go-to-point program sends)."""
        b, r = exact_rational(wheel_base, "wheel_base"), exact_rational(rho, "rho")
        if b <= 0:
            raise InputError(f"wheel_base must be > 0, got {b}", field="wheel_base",
                             allowed="metres > 0")
        return cls(r, r * b / 2, 2 * r / b, r)

    def __call__(self, cmd: Polar2D[Fraction]) -> Polar2D[Fraction]:
        v, w = abs(exact_rational(cmd.rad, "cmd.rad")), abs(exact_rational(cmd.theta, "cmd.theta"))
        return Polar2D(self.lin_per_lin * v + self.lin_per_ang * w,
                       self.ang_per_lin * v + self.ang_per_ang * w)


@dataclass(frozen=True)
class TableMotorPrec:
    """``motorPrec`` as a table ``(v, ω) → (ε_v, ε_ω)`` of the commands actually used (e.g. the
    four of the go-to-point program, measured on a robot). A command not in the table is an
    :class:`~roscert.errors.AssumptionError`: nothing is known about its accuracy."""

    table: Mapping[tuple[Fraction, Fraction], tuple[Fraction, Fraction]]

    def __call__(self, cmd: Polar2D[Fraction]) -> Polar2D[Fraction]:
        key = (exact_rational(cmd.rad, "cmd.rad"), exact_rational(cmd.theta, "cmd.theta"))
        if key not in self.table:
            raise AssumptionError(f"motorPrec is not known for the command {key}",
                                  field="motor_prec",
                                  allowed=", ".join(str(k) for k in self.table))
        ev, ew = self.table[key]
        return Polar2D(exact_rational(ev, "motor_prec"), exact_rational(ew, "motor_prec"))


def default_motor_prec() -> AffineMotorPrec:
    """2 % per wheel on the iRobot Create's 0.26 m wheel base (``docs/icreate-bounds.md``)."""
    return AffineMotorPrec.from_wheels(Q(13, 50), Q(1, 50))


@dataclass(frozen=True)
class ICreateParams:
    """The parameters of ``icreateMoveToLoc`` (spec §2.3; ROSCoq names in brackets). Times in
    seconds, distances in metres, angles in radians, all exact rationals.

    * ``rotspeed`` [``rotspeed``] — turning speed, rad/s, > 0;
    * ``linspeed`` [``linspeed``, paper ``speed``] — driving speed, m/s, > 0;
    * ``del_res`` [``delRes``] — the program's delays have denominator ``del_res`` (1000 = ms);
    * ``del_eps`` [``delEps``] — precision of the real-to-integer approximation in ``tapprox``;
    * ``delay`` [``delay``] — pause between stopping the turn and starting to drive, > 0;
    * ``reac_time`` [``reacTime``] — the robot obeys a command within this time, ≥ 0;
    * ``motor_prec`` [``motorPrec``] — actuation accuracy per command (:data:`MotorPrec`);
    * ``proc_time`` [``procTime``] — the controller's nominal processing time, ≥ 0;
    * ``send_time_acc`` [``sendTimeAcc``] — send times are within this of nominal, > 0;
    * ``expected_deliv_delay`` [``expectedDelivDelay``], ``deliv_delay_var``
      [``delivDelayVar``] — every delivery delay ``δ`` has ``|δ − expected| ≤ var``, both > 0;
    * ``min_gap`` [``minGap``] — events at one location are at least this far apart (the
      network model's event spacing, not a parameter of the paper's proof), > 0.

    Construction checks positivity and the target-independent hypotheses of §2.5:
    ``motorPrec0``, ``delayLargeEnough`` and ``speedTransErrTrans``; :meth:`check_target` checks
    ``nztp`` and ``ThetaErrLe90`` for a target. A broken one raises
    :class:`~roscert.errors.AssumptionError` naming it and the field.
    """

    rotspeed: Fraction = Q(1, 2)
    linspeed: Fraction = Q(1, 10)
    del_res: int = 1000
    del_eps: Fraction = Q(1, 10000)
    delay: Fraction = Q(1)
    reac_time: Fraction = Q(1, 10)
    motor_prec: MotorPrec = field(default_factory=default_motor_prec)
    proc_time: Fraction = Q(1, 1000)
    send_time_acc: Fraction = Q(1, 100)
    expected_deliv_delay: Fraction = Q(1, 200)
    deliv_delay_var: Fraction = Q(1, 200)
    min_gap: Fraction = Q(1, 10**6)

    def __post_init__(self) -> None:
        for name in ("rotspeed", "linspeed", "del_eps", "delay", "reac_time", "proc_time",
                     "send_time_acc", "expected_deliv_delay", "deliv_delay_var", "min_gap"):
            object.__setattr__(self, name, exact_rational(getattr(self, name), name))
        if isinstance(self.del_res, bool) or not isinstance(self.del_res, int) or self.del_res <= 0:
            raise InputError(f"del_res must be a positive integer, got {self.del_res!r}",
                             field="del_res", allowed="integer >= 1 (delRes : ℤ>0)")
        for name in ("rotspeed", "linspeed", "del_eps", "delay", "send_time_acc",
                     "expected_deliv_delay", "deliv_delay_var", "min_gap"):
            if getattr(self, name) <= 0:
                raise InputError(f"{name} must be > 0, got {getattr(self, name)}", field=name,
                                 allowed="rational > 0")
        for name in ("reac_time", "proc_time"):
            if getattr(self, name) < 0:
                raise InputError(f"{name} must be >= 0, got {getattr(self, name)}", field=name,
                                 allowed="rational >= 0 (QTime)")
        zero = self.motor_prec(Polar2D(Q(0), Q(0)))
        if zero.rad != 0 or zero.theta != 0:
            raise AssumptionError(f"motorPrec0 fails: motorPrec(0, 0) = ({zero.rad}, "
                                  f"{zero.theta})", field="motor_prec",
                                  allowed="motorPrec(0, 0) = (0, 0)")
        if not self.reac_time + 2 * self.e2e_del_var < self.delay:
            raise AssumptionError(
                f"delayLargeEnough fails: reacTime + 2(sendTimeAcc + delivDelayVar) = "
                f"{self.reac_time + 2 * self.e2e_del_var} is not < delay = {self.delay}",
                field="delay", allowed=f"> {self.reac_time + 2 * self.e2e_del_var} seconds")
        ev, _ = self.eps(Polar2D(self.linspeed, Q(0)))
        if self.linspeed - ev < 0:
            raise AssumptionError(f"speedTransErrTrans fails: linspeed − ε_v(linspeed, 0) = "
                                  f"{self.linspeed - ev} < 0", field="motor_prec",
                                  allowed=f"ε_v(linspeed, 0) <= {self.linspeed}")

    @property
    def e2e_del_var(self) -> Fraction:
        """``sendTimeAcc + delivDelayVar`` (half of ROSCoq's ``E2EDelVar``), seconds."""
        return self.send_time_acc + self.deliv_delay_var

    def eps(self, cmd: Polar2D[Fraction]) -> tuple[Fraction, Fraction]:
        """``(ε_v(cmd), ε_ω(cmd))``, checked to be exact rationals ≥ 0 (``ℚ≥0``)."""
        p = self.motor_prec(cmd)
        ev = exact_rational(p.rad, "motor_prec.rad")
        ew = exact_rational(p.theta, "motor_prec.theta")
        if ev < 0 or ew < 0:
            raise AssumptionError(f"motorPrec({cmd.rad}, {cmd.theta}) = ({ev}, {ew}) is negative",
                                  field="motor_prec", allowed="values in ℚ≥0")
        return ev, ew

    def check_target(self, target: Cart2D[Fraction]) -> None:
        """The target-dependent hypotheses: ``nztp`` (``0 < |target|``) and ``ThetaErrLe90``
        (``θErrTrans + θErrTurn ≤ π/2``), the latter decided rigorously on arb balls."""
        from roscert.robots.icreate._bounds import paper_bounds

        tx, ty = exact_rational(target.x, "target.x"), exact_rational(target.y, "target.y")
        if tx == 0 and ty == 0:
            raise AssumptionError("nztp fails: the target is the robot's start (0, 0)",
                                  field="target", allowed="a non-zero vector (0 < |target|)")
        pb = paper_bounds(Cart2D(tx, ty), self)
        if not pb.theta_err_le_90:
            hi = pb.big_theta.hi  # exact; float() of a huge one (a 1e400 m/s linspeed) overflows
            shown = f"≈ {float(hi):.6g}" if abs(hi) < 10**6 else "> 10^6"
            raise AssumptionError(
                f"ThetaErrLe90 fails: θErrTrans + θErrTurn {shown} rad "
                f"is not <= π/2 (the target is too far or the turn/drive errors too large)",
                field="target",
                allowed="targets with θErrTrans + θErrTurn <= π/2")

    def replace(self, **changes: Any) -> ICreateParams:
        """A copy with some fields changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        for k in changes:
            if k not in values:
                raise InputError(f"unknown parameter {k!r}", field=k,
                                 allowed=", ".join(values))
        values.update(changes)
        return ICreateParams(**values)


DEFAULT_PARAMS = ICreateParams()
"""The defaults: the paper's program constants (``icreateConcrete.v``: 1/2 rad/s, 1/10 m/s,
ms resolution, ``delEps`` = 10⁻⁴, 1 s delay) with hardware and network values justified in
``docs/icreate-bounds.md``."""
