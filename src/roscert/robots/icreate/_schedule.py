"""The iCreate instantiation of the verifier's kernel (trusted: ``docs/trusted-base.md``).

Review note: this is the whole mapping from the CPS's parameters to the kernel's inputs — the
program's actual commands (exact rationals), ``motorPrec`` of each command (``ε_v``, ``ε_ω``),
``reacTime``, and the ``SwSemantics``/``accDelDelay`` timing numbers. A mistake here would prove a
box for the wrong specs, so it is kept to exactly that.
"""

from __future__ import annotations

from fractions import Fraction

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
    p = params
    ivs = receive_intervals([d for d, _ in cmds], p.proc_time, p.send_time_acc,
                            p.expected_deliv_delay - p.deliv_delay_var,
                            p.expected_deliv_delay + p.deliv_delay_var)
    vcs = []
    for iv, (_, c) in zip(ivs, cmds, strict=True):
        ev, ew = p.eps(c)
        vcs.append(VelocityCommand(iv, c.rad, c.theta, ev, ew))
    return cmds, UnicycleSchedule(tuple(vcs), p.reac_time, reference=(target.x, target.y))
