"""A generic velocity actuator device spec: ROSCoq's ``HwAgent`` pattern (spec §2.2).

Commands arrive on one topic; each command's components become ``changesTo`` targets of named
signals (for the iCreate: ``Polar2D`` → ``linear = rad`` m/s and ``angular = θ`` rad/s), each with
the reaction time ``reacTime`` and an accuracy ``motorPrec(cmd)`` that depends on the whole
command. The spec is a :class:`roscert.agents.DeviceSpec`: :meth:`VelocityActuator.check` decides
it exactly on a piecewise-linear run, :meth:`VelocityActuator.envelope` returns the allowed set
the simulator's plants sample from and the verifier integrates.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert.agents import EnvelopePhase, QInterval, VelocityEnvelope
from roscert.errors import SpecError
from roscert.geometry import Polar2D
from roscert.loe import Event, Topic, Violation
from roscert.physics._predicates import changes_to_witness
from roscert.physics._signal import PiecewisePolynomial

Q = Fraction


def polar_components(cmd: Polar2D[Fraction]) -> tuple[Fraction, Fraction]:
    """``(rad, θ)`` of a ``Polar2D`` velocity command: linear m/s, angular rad/s."""
    return cmd.rad, cmd.theta


@dataclass(frozen=True)
class VelocityActuator:
    """A velocity actuator (ROSCoq ``HwAgent``; the train's ``SlowMotorQ`` is the one-signal,
    ε = 0 case).

    * ``topic`` — the command topic (``VELOCITY``);
    * ``signals`` — names of the actuated signals in the device's view, e.g.
      ``("linear", "angular")``; the view given to :meth:`check` maps each name to a signal;
    * ``components(cmd)`` — the target value of each signal for a command payload;
    * ``reac_time`` — ``reacTime``, seconds ≥ 0;
    * ``motor_prec(cmd)`` — ``motorPrec``: the accuracy ``ε ≥ 0`` of each signal for ``cmd``;
    * ``initial_cmd`` — the command in force before any is received (``initialVel``, at time 0);
    * ``initial_values`` — the signals' values at time 0.

    ``HwAgent ic evs`` ⇔ for every rational ``t``, with ``(cmd, tm)`` the latest command received
    strictly before ``t`` (``lastPayloadAndTime``, default ``(initial_cmd, 0)``), every signal
    satisfies ``changesTo(f, tm, t, component(cmd), reacTime, ε(cmd))`` (independent witnesses);
    and every event of the device is a receive (the intended form of ``onlyRecvEvts``, spec §1.4
    item 5).
    """

    topic: Topic
    signals: tuple[str, ...]
    components: Callable[[Any], Sequence[Fraction]]
    reac_time: Fraction
    motor_prec: Callable[[Any], Sequence[Fraction]]
    initial_cmd: Any
    initial_values: tuple[Fraction, ...] | None = None

    def __post_init__(self) -> None:
        if self.reac_time < 0:
            raise SpecError(f"reac_time must be >= 0, got {self.reac_time}", field="reac_time",
                            allowed="rational >= 0 (seconds)")
        if self.initial_values is None:
            object.__setattr__(self, "initial_values", tuple(Q(0) for _ in self.signals))
        assert self.initial_values is not None
        if len(self.initial_values) != len(self.signals):
            raise SpecError("one initial value per signal", field="initial_values",
                            allowed=f"{len(self.signals)} values")
        self._targets(self.initial_cmd)

    def _targets(self, cmd: Any) -> list[tuple[Fraction, Fraction]]:
        """``[(target, eps)]`` per signal for ``cmd``, validated."""
        comps = list(self.components(cmd))
        precs = list(self.motor_prec(cmd))
        if len(comps) != len(self.signals) or len(precs) != len(self.signals):
            raise SpecError(f"command {cmd!r} gives {len(comps)} components and {len(precs)} "
                            f"accuracies", field="components/motor_prec",
                            allowed=f"{len(self.signals)} each ({', '.join(self.signals)})")
        out = []
        for name, c, e in zip(self.signals, comps, precs, strict=True):
            if not isinstance(c, Fraction | int) or not isinstance(e, Fraction | int):
                raise SpecError(f"{name}: target and accuracy must be exact rationals, got "
                                f"{c!r}, {e!r}", field="components/motor_prec",
                                allowed="int or fractions.Fraction")
            if e < 0:
                raise SpecError(f"motor_prec({cmd!r}) for {name} is {e}", field="motor_prec",
                                allowed="rational >= 0")
            out.append((Q(c), Q(e)))
        return out

    def commands(self, local_events: Sequence[Event]) -> list[tuple[Fraction, Any]]:
        """``[(tm, cmd)]``: the default command at 0, then every receive on ``topic`` in order."""
        out: list[tuple[Fraction, Any]] = [(Q(0), self.initial_cmd)]
        for e in local_events:
            if e.is_receive and e.message.topic == self.topic:
                out.append((e.time, e.message.payload))
        return out

    def phases_for(self, tm: Fraction, end: Fraction | None, cmd: Any,
                   before: Sequence[QInterval | Fraction]) -> dict[str, EnvelopePhase]:
        """The ``changesTo`` phase each signal enters when ``cmd`` arrives at ``tm`` (seconds),
        given each signal's value (or bounds) ``before`` at ``tm``."""
        return {name: EnvelopePhase(QInterval.point(tm), None if end is None else
                                    QInterval.point(end), QInterval.coerce(b, "before"), v, e,
                                    self.reac_time)
                for name, (v, e), b in zip(self.signals, self._targets(cmd), before, strict=True)}

    def envelope(self, local_events: Sequence[Event]) -> dict[str, VelocityEnvelope]:
        """One :class:`VelocityEnvelope` per signal: a phase for the default command at 0 and one
        per received command. Without physics, ``f(tm)`` is bounded by the previous phase's
        point-wise bounds at ``tm`` (sound)."""
        assert self.initial_values is not None
        cmds = self.commands(local_events)
        phases: dict[str, list[EnvelopePhase]] = {s: [] for s in self.signals}
        before: list[QInterval | Fraction] = list(self.initial_values)
        for k, (tm, cmd) in enumerate(cmds):
            end = cmds[k + 1][0] if k + 1 < len(cmds) else None
            ph = self.phases_for(tm, end, cmd, before)
            for s in self.signals:
                phases[s].append(ph[s])
            if end is not None:
                before = [ph[s].bounds_at(end) for s in self.signals]
        return {s: VelocityEnvelope(s, QInterval.point(v), tuple(phases[s]))
                for s, v in zip(self.signals, self.initial_values, strict=True)}

    def check(self, physics: Mapping[str, PiecewisePolynomial], local_events: Sequence[Event]
              ) -> list[Violation]:
        """Decide ``HwAgent`` exactly on piecewise-linear signals ``physics[name]``.

        ``changesTo(f, tm, t, …)`` is monotone in ``t`` (a witness for ``t`` serves every earlier
        ``t``), so for a command in force on ``(tm, tm_next]`` it suffices to decide it at
        ``tm_next``; for the last command at a time after which ``f`` is constant and the
        reaction is over.
        """
        assert self.initial_values is not None
        out: list[Violation] = []
        for e in local_events:
            if not e.is_receive:
                out.append(Violation("HwAgent.onlyRecvEvts", (e.ref,),
                                     "a velocity actuator only receives; this event is a send"))
        missing = [s for s in self.signals if s not in physics]
        if missing:
            raise SpecError(f"the device view lacks signals {missing}", field="view",
                            allowed=", ".join(self.signals))
        for s, v0 in zip(self.signals, self.initial_values, strict=True):
            if physics[s](0) != v0:
                out.append(Violation("HwAgent.initial", (), f"{s}(0) = {physics[s](0)}, "
                                     f"must be {v0}"))
        cmds = self.commands(local_events)
        recvs = [e for e in local_events if e.is_receive and e.message.topic == self.topic]
        for k, (tm, cmd) in enumerate(cmds):
            if k + 1 < len(cmds):
                t = cmds[k + 1][0]
            else:
                t = max(max(physics[s].knots[-1] for s in self.signals), tm + self.reac_time) + 1
            refs = (recvs[k - 1].ref,) if k > 0 else ()
            for s, (v, eps) in zip(self.signals, self._targets(cmd), strict=True):
                if t > tm and changes_to_witness(physics[s], tm, t, v, self.reac_time, eps) is None:
                    out.append(Violation(
                        "HwAgent.changesTo", refs,
                        f"{s} does not satisfy changesTo(tm={tm}, t={t}, v={v}, "
                        f"reacTime={self.reac_time}, eps={eps}) for command {cmd!r}"))
        return out
