"""The iCreate instantiation of the verifier's kernel (trusted: ``docs/trusted-base.md``).

Review note: this is the whole mapping from the CPS's parameters to the kernel's inputs — the
program's actual commands (exact rationals; :func:`commands_schedule`, shared with the box
instantiation ``_region_schedule.py``), ``motorPrec`` of each command (``ε_v``, ``ε_ω``),
``reacTime``, and the ``SwSemantics``/``accDelDelay`` timing numbers. A mistake here would prove a
box for the wrong specs, so it is kept to exactly that.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from roscert.agents import QInterval
from roscert.geometry import Cart2D, Polar2D
from roscert.robots.icreate._params import ICreateParams
from roscert.robots.icreate._program import robot_pure_program
from roscert.verify import UnicycleSchedule, VelocityCommand, receive_intervals


def schedule_for(target: Cart2D[Fraction], params: ICreateParams
                 ) -> tuple[list[tuple[Fraction, Polar2D[Fraction]]], UnicycleSchedule]:
    """The program's exact commands for ``target`` and the kernel's view of them: each command
    with ``motorPrec`` and the interval of its receive time at ``MOVABLEBASE`` (seconds after the
    controller's receipt of the target: ``SwSemantics`` + ``accDelDelay``)."""
    cmds = robot_pure_program(target, params)
    return cmds, commands_schedule(cmds, params, (target.x, target.y))


def commands_schedule(cmds: Sequence[tuple[Fraction | QInterval, Polar2D[Fraction]]],
                      params: ICreateParams, reference: tuple[Fraction, Fraction]
                      ) -> UnicycleSchedule:
    """The kernel's schedule for the program's ``(delay, command)`` outputs (a
    :class:`~roscert.agents.QInterval` delay stands for every rational delay in it, seconds):
    each command with ``motorPrec`` (``ε_v``, ``ε_ω``) and its receive-time interval
    (``SwSemantics`` + ``accDelDelay``), obeyed within ``reacTime``; ``reference`` is the target
    frame's X' direction."""
    p = params
    ivs = receive_intervals([d for d, _ in cmds], p.proc_time, p.send_time_acc,
                            p.expected_deliv_delay - p.deliv_delay_var,
                            p.expected_deliv_delay + p.deliv_delay_var)
    vcs = []
    for iv, (_, c) in zip(ivs, cmds, strict=True):
        ev, ew = p.eps(c)
        vcs.append(VelocityCommand(iv, c.rad, c.theta, ev, ew))
    return UnicycleSchedule(tuple(vcs), p.reac_time, reference=reference)
