"""KERNEL — the envelope of a signal driven by a sequence of ``changesTo`` commands.

Review notes
------------
ROSCoq's actuator primitive (spec §1.1): after a command ``(v, ε)`` received at ``tm`` there is a
``tr ∈ [tm, tm + R]`` with ``|f(s) − v| ≤ ε`` on ``[tr, t]`` and ``between(f(s), f(tm), v, ε)`` on
``[tm, tr]``, where ``t`` ranges over the times at which that command is still the latest one
(up to and including the next command's receive time). The point-wise consequence, used by every
bound the kernel derives, is :meth:`roscert.agents.EnvelopePhase.bounds_at`; the time-interval
bookkeeping (a phase may be active while its start or the next command's start is uncertain) is
:meth:`roscert.agents.VelocityEnvelope.bounds_at`. Both live in ``roscert/agents/_device.py``,
which is therefore part of the trusted base.

What this module adds is ``f(tm)`` for each command, which the phases need: at the receive time
``t_k`` of command ``k`` the latest command strictly before ``t_k`` is ``k − 1`` (receives are
ordered), so ``f(t_k)`` obeys phase ``k − 1``: its settled band if ``t_k`` is surely after
``t_{k−1} + R``, else its transition bounds (which contain the band). Before the first command the
signal lies in ``initial`` (for the iCreate: exactly 0, from ``initialVel`` and ``motorPrec0``).

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from roscert.agents import EnvelopePhase, QInterval, VelocityEnvelope
from roscert.errors import SpecError

__all__ = ["changes_to_envelope"]


def changes_to_envelope(signal: str, initial: QInterval, starts: Sequence[QInterval],
                        targets: Sequence[Fraction], eps: Sequence[Fraction],
                        reaction_time: Fraction, *, last_ends: QInterval | None = None
                        ) -> VelocityEnvelope:
    """The envelope of ``signal`` under commands ``targets[k]`` (accuracy ``eps[k]``) received at
    times in ``starts[k]`` (seconds, ordered), each obeyed within ``reaction_time`` (``reacTime``)
    in the sense of ``changesTo``. ``last_ends`` bounds when the last phase stops governing (``None``:
    it governs forever)."""
    n = len(starts)
    if not (len(targets) == len(eps) == n):
        raise SpecError("starts, targets and eps must have one entry per command",
                        field="commands", allowed="equal lengths")
    for k in range(1, n):
        if starts[k].lo < starts[k - 1].lo or starts[k].hi < starts[k - 1].hi:
            raise SpecError(f"{signal}: command {k} may be received before command {k - 1}",
                            field=f"starts[{k}]", allowed="intervals in receive order")
    phases: list[EnvelopePhase] = []
    for k in range(n):
        if k == 0:
            before = initial
        else:
            prev = phases[k - 1]
            before = (prev.settled_bounds() if starts[k].lo >= prev.settled_by()
                      else prev.transition_bounds())
        end = starts[k + 1] if k + 1 < n else last_ends
        phases.append(EnvelopePhase(start=starts[k], end=end, before=before, target=targets[k],
                                    eps=eps[k], reaction_time=reaction_time))
    return VelocityEnvelope(signal, initial, tuple(phases))
