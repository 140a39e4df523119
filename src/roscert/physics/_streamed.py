"""TRUSTED (``approach``, ``band``, read by the closed-loop rule) — a motor model for *streamed*
velocity commands: a rate-limited setpoint plus a tracking band.

Why a second motor model. :class:`~roscert.physics.VelocityActuator` is ROSCoq's ``HwAgent``:
after each command the signal has ``reacTime`` to reach the command's band, and before that it
may stay anywhere between its old value and the band. Every command restarts that window, so
when commands stream faster than ``reacTime`` (10–50 Hz feedback loops) the spec admits a motor
that never obeys: it can hold its old speed forever. Real drivers do not behave so: they follow
the *latest* command through a rate limiter (ros_control's ``diff_drive_controller``
``has_acceleration_limits``, the nav2 / yocs velocity smoothers) and a wheel-speed loop that
tracks the limited setpoint within a relative error. :class:`RateLimitedActuator` is that model:

* the setpoint ``g`` starts at the initial value and moves towards the latest command's target
  ``c`` (received strictly before ``t``) at exactly ``max_accel`` (units/s, e.g. m/s²) until it
  reaches it: ``g' = max_accel · sign(c − g)``; a repeated command changes nothing, so progress
  is never lost;
* the signal stays in the tracking band ``|f(t) − g(t)| ≤ rel_error·|g(t)| + abs_error``; with
  ``abs_error = 0`` a setpoint of 0 means the motor is stopped.

Every command is obeyed within ``|c − g|/max_accel`` seconds, and "never obeys" is excluded.
The spec is a :class:`~roscert.agents.DeviceSpec`: :meth:`check` decides it exactly on
piecewise-linear signals, :meth:`envelope` gives ``changesTo`` phases that contain it (for the
plants and validation), :meth:`setpoint` the exact setpoint of a trace (for the simulator,
which realises ``f = λ·g`` with ``λ`` in ``[1 − rel_error, 1 + rel_error]`` chosen by the plant).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert._checks import exact_rational
from roscert.agents import EnvelopePhase, QInterval, VelocityEnvelope
from roscert.errors import SpecError
from roscert.loe import Event, Topic, Violation
from roscert.physics._signal import PiecewisePolynomial

__all__ = ["RateLimitedActuator", "approach"]

Q = Fraction


def approach(g: Fraction, c: Fraction, rate: Fraction, d: Fraction) -> Fraction:
    """The setpoint ``d`` seconds after it was ``g``, moving towards ``c`` at ``rate``
    (non-decreasing in ``g``, in ``c`` and, towards ``c``, in ``d``)."""
    step = rate * d
    if abs(c - g) <= step:
        return c
    return g + step if c > g else g - step


@dataclass(frozen=True)
class RateLimitedActuator:
    """A rate-limited velocity actuator for streamed commands (module doc).

    * ``topic`` — the command topic; ``signals`` — the actuated signals' names in the device's
      view; ``components(cmd)`` — each signal's target for a command payload;
    * ``max_accel`` — per signal, the setpoint's rate of change (units/s, > 0);
    * ``rel_error`` (in ``[0, 1)``) and ``abs_error`` (≥ 0) — the tracking band;
    * ``initial_cmd`` — the command in force at time 0; ``initial_values`` — the signals' (and
      setpoints') values at time 0 (default 0)."""

    topic: Topic
    signals: tuple[str, ...]
    components: Callable[[Any], Sequence[Any]]
    max_accel: tuple[Fraction, ...]
    rel_error: Fraction
    initial_cmd: Any
    abs_error: Fraction = Q(0)
    initial_values: tuple[Fraction, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_accel", tuple(
            exact_rational(a, "max_accel", SpecError) for a in self.max_accel))
        for name in ("rel_error", "abs_error"):
            object.__setattr__(self, name, exact_rational(getattr(self, name), name, SpecError))
        if len(self.max_accel) != len(self.signals) or any(a <= 0 for a in self.max_accel):
            raise SpecError(f"max_accel {self.max_accel} for signals {self.signals}",
                            field="max_accel", allowed=f"{len(self.signals)} rationals > 0")
        if not 0 <= self.rel_error < 1:
            raise SpecError(f"rel_error must be in [0, 1), got {self.rel_error}",
                            field="rel_error", allowed="0 <= rel_error < 1")
        if self.abs_error < 0:
            raise SpecError(f"abs_error must be >= 0, got {self.abs_error}", field="abs_error",
                            allowed="rational >= 0")
        if self.initial_values is None:
            object.__setattr__(self, "initial_values", tuple(Q(0) for _ in self.signals))
        assert self.initial_values is not None
        if len(self.initial_values) != len(self.signals):
            raise SpecError("one initial value per signal", field="initial_values",
                            allowed=f"{len(self.signals)} values")
        self.targets(self.initial_cmd)

    def targets(self, cmd: Any) -> list[Fraction]:
        """Each signal's exact target for ``cmd``, validated."""
        comps = list(self.components(cmd))
        if len(comps) != len(self.signals):
            raise SpecError(f"command {cmd!r} gives {len(comps)} components",
                            field="components", allowed=f"{len(self.signals)}")
        return [exact_rational(c, "components", SpecError) for c in comps]

    def band(self, g: Fraction) -> Fraction:
        """The tracking error allowed at setpoint ``g``: ``rel_error·|g| + abs_error``."""
        return self.rel_error * abs(g) + self.abs_error

    def commands(self, local_events: Sequence[Event]) -> list[tuple[Fraction, Any]]:
        """``[(tm, cmd)]``: the initial command at 0, then every receive on ``topic``."""
        out: list[tuple[Fraction, Any]] = [(Q(0), self.initial_cmd)]
        out += [(e.time, e.message.payload) for e in local_events
                if e.is_receive and e.message.topic == self.topic]
        return out

    def setpoint(self, local_events: Sequence[Event], index: int) -> PiecewisePolynomial:
        """The exact setpoint ``g`` of signal ``signals[index]`` under the trace's commands."""
        assert self.initial_values is not None
        rate = self.max_accel[index]
        cmds = self.commands(local_events)
        g = self.initial_values[index]
        pts: list[tuple[Fraction, Fraction]] = [(Q(0), g)]
        for k, (tm, cmd) in enumerate(cmds):
            c = self.targets(cmd)[index]
            end = cmds[k + 1][0] if k + 1 < len(cmds) else None
            pts.append((tm, g))
            reach = tm + abs(c - g) / rate
            if end is None or reach <= end:
                if reach > tm:
                    pts.append((reach, c))
                g = c
            else:
                g = approach(g, c, rate, end - tm)
                pts.append((end, g))
        dedup: list[tuple[Fraction, Fraction]] = []
        for t, v in pts:
            if dedup and dedup[-1][0] == t:
                continue
            dedup.append((t, v))
        return PiecewisePolynomial.piecewise_linear(dedup)

    def envelope(self, local_events: Sequence[Event]) -> dict[str, VelocityEnvelope]:
        """``changesTo`` phases containing the spec: for a command ``c`` at ``tm`` with setpoint
        ``g(tm)``, ``before`` = the band around ``g(tm)``, target ``c`` with ``ε`` = the band at
        ``c``, reaction time ``|c − g(tm)|/max_accel`` (the band's edges are monotone in ``g``)."""
        assert self.initial_values is not None
        cmds = self.commands(local_events)
        out = {}
        for i, s in enumerate(self.signals):
            g = self.setpoint(local_events, i)
            phases = []
            for k, (tm, cmd) in enumerate(cmds):
                c, gt = self.targets(cmd)[i], g(tm)
                end = QInterval.point(cmds[k + 1][0]) if k + 1 < len(cmds) else None
                phases.append(EnvelopePhase(QInterval.point(tm), end,
                                            QInterval(gt - self.band(gt), gt + self.band(gt)),
                                            c, self.band(c), abs(c - gt) / self.max_accel[i]))
            out[s] = VelocityEnvelope(s, QInterval.point(self.initial_values[i]), tuple(phases))
        return out

    def check(self, physics: Mapping[str, PiecewisePolynomial], local_events: Sequence[Event]
              ) -> list[Violation]:
        """Decide the spec on piecewise-linear signals ``physics[name]``: ``f − g`` and ``|g|``
        are linear between the knots of ``f`` and ``g`` and the zeros of ``g``, so the band is
        checked exactly at those points (and the final pieces must agree in slope)."""
        assert self.initial_values is not None
        out: list[Violation] = []
        for e in local_events:
            if not e.is_receive:
                out.append(Violation("RateLimited.onlyRecvEvts", (e.ref,),
                                     "an actuator only receives; this event is a send"))
        for i, s in enumerate(self.signals):
            if s not in physics:
                raise SpecError(f"the device view lacks signal {s!r}", field="view",
                                allowed=", ".join(self.signals))
            f, g = physics[s], self.setpoint(local_events, i)
            if f.degree > 1:
                out.append(Violation("RateLimited.band", (), f"{s} is not piecewise linear"))
                continue
            pts = set(f.knots) | set(g.knots)
            for k, t0 in enumerate(g.knots):
                a, b = g.coeffs[k][0], g.coeffs[k][1] if len(g.coeffs[k]) > 1 else Q(0)
                if b != 0 and -a / b > 0:
                    z = t0 - a / b
                    if g.piece_end(k) is None or z < g.piece_end(k):  # type: ignore[operator]
                        pts.add(z)
            last = max(pts)
            pts.add(last + 1)
            for t in sorted(pts):
                if abs(f(t) - g(t)) > self.band(g(t)):
                    out.append(Violation("RateLimited.band", (),
                                         f"{s}({t}) = {f(t)}, setpoint {g(t)}: off by more than "
                                         f"{self.band(g(t))}"))
                    break
            fs, gs = (f.coeffs[-1] + (Q(0),))[1], (g.coeffs[-1] + (Q(0),))[1]
            if fs != gs:
                out.append(Violation("RateLimited.band", (),
                                     f"{s} ends with slope {fs}, its setpoint with {gs}"))
        return out
