"""The iCreate instantiation of the kernel for a *box* of targets. TRUSTED
(``docs/trusted-base.md``).

Review note: for every target ``t`` of the box (``x ∈ [xlo, xhi]``, ``y ∈ [ylo, yhi]``, or
``[ylo, yhi)`` when ``y_open``), the program's commands for ``t`` must be behaviours of the
schedule returned here. The program runs on :class:`~roscert.verify.BoxField` balls containing the
box (so its outputs contain every target's outputs; a branch it cannot decide raises
``BranchUndecided``); the velocity commands do not depend on ``t`` beyond the decided sign, and
each delay ball is narrowed to the rationals with denominator ``delRes`` inside it (``tapprox``
returns ``R2ZApprox(·)/delRes``, spec §2.4), giving an interval of delays. Receive times are then
the kernel's hull over those delay intervals (:func:`~roscert.verify.receive_intervals`),
``motorPrec`` and ``reacTime`` by the same ``commands_schedule`` as
:func:`~roscert.robots.icreate.schedule_for`. :func:`prove_leaf` proves the error bound at rest
for exactly the targets of the box the schedule was made for.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from flint import arb

from roscert.agents import QInterval
from roscert.geometry import Cart2D, Polar2D
from roscert.robots.icreate._params import ICreateParams
from roscert.robots.icreate._program import robot_pure_program
from roscert.robots.icreate._schedule import commands_schedule
from roscert.verify import (
    BoxField,
    Proved,
    TargetError,
    UnicycleSchedule,
    prove_reach,
    prove_target_error,
)

__all__ = ["PREC", "prove_leaf", "schedule_for_box"]

PREC = 128
"""Working precision (bits) of the program's run on balls."""


def _exact(x: arb) -> Fraction:
    m, e = x.mid().man_exp()
    mi, ei = int(m), int(e)
    return Fraction(mi << ei) if ei >= 0 else Fraction(mi, 1 << -ei)


def _grid_interval(d: Any, den: int) -> QInterval:
    """The rationals ``k/den`` inside the ball (or the rational) ``d``, as an interval."""
    if isinstance(d, Fraction):
        return QInterval.point(d)
    lo, hi = _exact(d.lower()), _exact(d.upper())
    return QInterval(Fraction(-((-lo * den) // 1), den), Fraction((hi * den) // 1, den))


def schedule_for_box(x: tuple[Fraction, Fraction], y: tuple[Fraction, Fraction], y_open: bool,
                     params: ICreateParams
                     ) -> tuple[list[tuple[QInterval, Polar2D[Fraction]]], UnicycleSchedule]:
    """The program's commands for every target of the box (each delay as an interval of
    rationals, seconds) and a schedule covering all of them, whose reference direction (target
    frame X') is the box's centre. Raises ``BranchUndecided`` where the program's branch is not
    decided on the box."""
    p = params
    field = BoxField(PREC)
    xb = field.input(x[0], x[1])
    yb = field.input(y[0], y[1], y_open)
    cmds = robot_pure_program(Cart2D(xb, yb), p, field=field)
    out: list[tuple[QInterval, Polar2D[Fraction]]] = []
    for d, c in cmds:
        if not (isinstance(d, Fraction) or (isinstance(d, arb) and d.is_finite())):
            raise ArithmeticError(f"delay {d!r} is neither a rational nor a finite ball")
        out.append((_grid_interval(d, p.del_res), c))
    centre = ((x[0] + x[1]) / 2, (y[0] + y[1]) / 2)
    return out, commands_schedule(out, p, centre)


def prove_leaf(x: tuple[Fraction, Fraction], y: tuple[Fraction, Fraction], y_open: bool,
               params: ICreateParams, *, tolerance: Fraction, budget: int
               ) -> tuple[tuple[QInterval, ...], Proved[TargetError]]:
    """The program's delay intervals on the box and the kernel's error proof at rest for its
    targets (``tolerance``/``budget``: the reach refinement, metres / bisections); raises
    :class:`~roscert.errors.BranchUndecided` when the program branches inside the box."""
    cmds, schedule = schedule_for_box(x, y, y_open, params)
    reach = prove_reach(schedule, events={}, rest=True, tolerance=tolerance, budget=budget)
    return (tuple(d for d, _ in cmds),
            prove_target_error(reach, QInterval(*x), QInterval(*y), "rest"))
