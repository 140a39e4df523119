"""The train CPS (spec §3, ``examples/train.v``) from roscert's public API: locations, the two
``ProximitySensor`` devices, the ``SlowMotorQ`` motor, the controller node running
``SwControllerProgram`` (``_program.py``), the network and the physical model."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, cast

from roscert.agents import DeviceEnvelope, SoftwareAgent
from roscert.cps import (
    CPS,
    CPSBuilder,
    DelayBounds,
    DeviceAgent,
    NetworkModel,
    PhysicalModel,
    ZoneAlert,
)
from roscert.errors import SpecError
from roscert.loe import Event, Violation, mk_imm_mesg
from roscert.physics import PiecewisePolynomial, Train, TrainModel, VelocityActuator
from roscert.physics import check_train_physics as _check_train_physics
from roscert.robots.train._params import TrainParams
from roscert.robots.train._program import MOTOR, PSENSOR, controller_program

BASEMOTOR = "BASEMOTOR"
SWCONTROLLER = "SWCONTROLLER"
LEFT, RIGHT = False, True


def proxsensor(side: bool) -> str:
    """The location ``PROXSENSOR(side)``."""
    return "PROXSENSOR(right)" if side else "PROXSENSOR(left)"


def sensor_view(p: TrainParams, side: bool, train: Train) -> PiecewisePolynomial:
    """The sensor's ``DeviceView``: right ``d = rboundary − rEndPos``, left
    ``d = lEndPos − lboundary`` (metres)."""
    b = PiecewisePolynomial.constant(p.boundary)
    if side:
        return b - train.right_end(p.half_width)
    return train.left_end(p.half_width) + b


def _argmins(f: PiecewisePolynomial, a: Fraction, b: Fraction) -> list[Fraction]:
    """Candidate points where ``f`` (degree ≤ 2) attains its minimum on ``[a, b]``: the ends,
    the knots inside and the rational vertices of quadratic pieces."""
    pts = {a, b}
    for i, k in enumerate(f.knots):
        end = f.piece_end(i)
        if end is not None and end <= a or k >= b:
            continue
        if a < k:
            pts.add(k)
        cs = f.coeffs[i]
        if len(cs) == 3 and cs[2] != 0:
            v = k - cs[1] / (2 * cs[2])
            if a < v < b:
                pts.add(v)
    return sorted(pts)


def _somewhere_at_most(d: PiecewisePolynomial, lo: Fraction, hi: Fraction, a: Fraction) -> bool:
    """Whether some rational ``t`` in the open interval ``(lo, hi)`` has ``d(t) <= a``."""
    m = d.value_range(lo, hi)[0]
    if m != a:
        return m < a   # m < a: an open set of times near the minimiser has d < a
    # m == a: the set {d = a} is made of rational points (knots, vertices) and constant pieces
    pts = _argmins(d, lo, hi)
    cands = pts + [(x + y) / 2 for x, y in zip(pts, pts[1:], strict=False)]
    return any(lo < t < hi and d(t) <= a for t in cands)


@dataclass(frozen=True)
class ProximitySensor:
    """ROSCoq ``ProximitySensor alertDist maxDelay side`` (a device on ``d : Time → ℝ``, metres):

    (i) for every rational ``t`` with ``d(t) ≤ alertDist`` there is a send ``e`` with
    ``t < eTime e < t + maxDelay`` carrying ``mkImmMesg PSENSOR side``;
    (ii) every send event has such a ``t``.

    Decided exactly for piecewise-quadratic ``d``. A run is finite: (i) is required for the ``t``
    whose window ``(t, t + maxDelay)`` ends by ``horizon`` (seconds; ``None`` = no limit).
    """

    alert_dist: Fraction
    max_delay: Fraction
    side: bool
    horizon: Fraction | None = None

    def envelope(self, local_events: Sequence[Event]) -> DeviceEnvelope:
        return {}

    def check(self, physics: Any, local_events: Sequence[Event]) -> list[Violation]:
        d: PiecewisePolynomial = physics
        a, D = self.alert_dist, self.max_delay
        out: list[Violation] = []
        sends: list[Fraction] = []
        for e in local_events:
            if not e.is_send or e.message.topic != PSENSOR or e.message.payload is not self.side \
                    or e.message.delay != 0:
                out.append(Violation("ProximitySensor", (e.ref,),
                                     f"a proximity sensor only sends mkImmMesg PSENSOR "
                                     f"{self.side}; got {e.kind.value} {e.message!r}"))
                continue
            sends.append(e.time)
            lo_t = max(e.time - D, Fraction(0))
            if not _somewhere_at_most(d, lo_t, e.time, a):
                out.append(Violation("ProximitySensor(ii)", (e.ref,),
                                     f"send at {e.time} s: d > {a} m at every rational t in "
                                     f"({lo_t}, {e.time}) s"))
        # (i): the zone must be covered by the open windows (u − D, u); the complement of the
        # cover is a union of closed rational intervals (gaps) — each must avoid the zone.
        end = None if self.horizon is None else self.horizon - D
        if end is not None and end < 0:
            return out
        gaps: list[tuple[Fraction, Fraction | None]] = []
        cur = Fraction(0)
        for u in sorted(sends):
            if u - D >= cur:
                gaps.append((cur, u - D))
            cur = max(cur, u)
        gaps.append((cur, None))
        for g0, g1 in gaps:
            hi = g1 if end is None else (end if g1 is None else min(g1, end))
            if hi is None:
                # unbounded tail: beyond the last knot d is one polynomial
                hi = max(max(d.knots), g0) + 1
                lead = d.coeffs[-1][-1]
                if len(d.coeffs[-1]) > 1 and lead < 0:
                    out.append(Violation("ProximitySensor(i)", (),
                                         f"d decreases without bound after {g0} s and no send "
                                         f"covers it"))
                    continue
            if hi < g0:
                continue
            if d.value_range(g0, hi)[0] <= a:
                out.append(Violation("ProximitySensor(i)", (),
                                     f"d <= {a} m at some t in [{g0}, {hi}] s but no send in "
                                     f"(t, t + {D}) s"))
        return out


@dataclass(frozen=True)
class SlowMotorQ:
    """ROSCoq ``SlowMotorQ`` (a device on ``velX``, m/s): for every rational ``t``, with
    ``(v, tm)`` the last ``MOTOR`` payload received before ``t`` (default ``(initialVel, 0)``),
    some ``qt ∈ [tm, tm + reactionTime]`` has ``velX = v`` on ``[qt, t]`` and ``velX`` between
    ``velX(tm)`` and ``v`` on ``[tm, qt]`` — ``changesTo(velX, tm, t, v, reactionTime, 0)``, decided
    by :class:`roscert.physics.VelocityActuator`.

    ``policy`` (``docs/train.md``): ``"ignore_repeats"`` anchors a run of identical commands at
    its first receive (a repeat of the command in force does not restart the reaction window);
    ``"spacing"`` adds ``reactionTime < minGap`` for the motor's receives (consecutive receives
    more than ``reactionTime`` apart); ``"restart"`` is the spec literally.

    For :mod:`roscert.sim`: :attr:`signals`, :meth:`phases_for` (the phase a command starts, in
    constant time) and :meth:`starts_phase` (whether the last receive starts one).
    """

    reaction_time: Fraction
    initial_vel: Fraction
    policy: str

    @functools.cached_property
    def _act(self) -> VelocityActuator:
        return VelocityActuator(MOTOR, ("velX",), lambda v: (v,), self.reaction_time,
                                lambda v: (Fraction(0),), self.initial_vel, (self.initial_vel,))

    def _actuator(self) -> VelocityActuator:
        return self._act

    @property
    def signals(self) -> tuple[str, ...]:
        """The actuated signal: ``("velX",)`` (m/s)."""
        return ("velX",)

    def phases_for(self, tm: Fraction, end: Fraction | None, cmd: Any,
                   before: Sequence[Any]) -> dict[str, Any]:
        """The ``changesTo(velX, tm, ·, cmd, reactionTime, 0)`` phase a command received at
        ``tm`` (seconds) starts, with ``velX(tm)`` in ``before``."""
        return self._act.phases_for(tm, end, cmd, before)

    def starts_phase(self, local_events: Sequence[Event]) -> bool:
        """Whether the last local event (a receive) (re)starts the reaction window: always,
        except under ``ignore_repeats`` for a repeat of the previous command (``initialVel``
        before the first). Looks at the last two receives only."""
        if self.policy != "ignore_repeats" or not local_events:
            return True
        last = local_events[-1]
        prev = self.initial_vel
        for i in range(len(local_events) - 2, -1, -1):   # no copy of the trace
            e = local_events[i]
            if e.is_receive and e.message.topic == MOTOR:
                prev = e.message.payload
                break
        return bool(last.message.payload != prev)

    def effective(self, local_events: Sequence[Event]) -> list[Event]:
        """The receives that (re)start a reaction window under the policy."""
        evs = [e for e in local_events if e.is_receive and e.message.topic == MOTOR]
        if self.policy != "ignore_repeats":
            return evs
        out: list[Event] = []
        last = self.initial_vel
        for e in evs:
            if e.message.payload != last:
                out.append(e)
            last = e.message.payload
        return out

    def envelope(self, local_events: Sequence[Event]) -> DeviceEnvelope:
        return self._actuator().envelope(self.effective(local_events))

    def check(self, physics: Any, local_events: Sequence[Event]) -> list[Violation]:
        out: list[Violation] = []
        others = [e for e in local_events if not (e.is_receive and e.message.topic == MOTOR)]
        for e in others:
            out.append(Violation("SlowMotorQ", (e.ref,), "the motor only receives MOTOR commands"))
        if self.policy == "spacing":
            recvs = [e for e in local_events if e.is_receive]
            for a, b in zip(recvs, recvs[1:], strict=False):
                if not b.time - a.time > self.reaction_time:
                    out.append(Violation("reactionTimeGap", (a.ref, b.ref),
                                         f"motor receives {b.time - a.time} s apart, need > "
                                         f"reactionTime {self.reaction_time} s"))
        out += self._actuator().check(physics, self.effective(local_events))
        return out


def controller(p: TrainParams) -> SoftwareAgent[None]:
    """``ControllerNode``: the program with ``procTime``/``timingAcc``."""
    return SoftwareAgent(controller_program(p.speed), None, (PSENSOR,), (MOTOR,), p.proc_time,
                         p.timing_acc)


def train_cps(p: TrainParams, *, horizon: Fraction | None = None) -> CPS:
    """The train CPS for ``p``, observed until ``horizon`` (seconds; ``None`` = unbounded).

    The controller is checked against the reading ``p.controller_timing`` names: ``"legacy"``
    with ``possibleDeqSendOncePair`` (window ``procTime``), ``"swsemantics"`` with ``SwSemantics``;
    ``"window"`` (``t_r < t_s < t_r + 1``) with ``possibleDeqSendOncePair`` at ``procTime = 1``.
    """
    ctl = controller(p)
    if p.controller_timing == "window":
        ctl = SoftwareAgent(ctl.handler, None, ctl.subscribes, ctl.publishes, Fraction(1),
                            p.timing_acc)
    b = CPSBuilder().add_topic(MOTOR, PSENSOR)
    for side in (LEFT, RIGHT):
        sensor = ProximitySensor(p.alert_dist, p.max_delay, side, horizon)
        # the generative side of ProximitySensor for roscert.sim: a send within maxDelay of
        # every time the view is <= alertDist (greedy windows; the spec itself is the check)
        emission = ZoneAlert(p.alert_dist, p.max_delay, mk_imm_mesg(PSENSOR, side))
        b.add_agent(proxsensor(side), DeviceAgent(
            sensor, publishes=(PSENSOR,), view=functools.partial(sensor_view, p, side),
            emission=emission))
    b.add_agent(SWCONTROLLER, ctl, legacy=p.controller_timing != "swsemantics")
    b.add_agent(BASEMOTOR, DeviceAgent(
        SlowMotorQ(p.reaction_time, p.initial_vel, p.motor_policy), subscribes=(MOTOR,),
        view=lambda tr: {"velX": tr.vel_x}, drives={"velX": "vel_x"}))
    b.network(NetworkModel(DelayBounds.below(p.net_delay), p.min_gap))
    # TrainModel.assemble is typed with dict instead of Mapping; it is a PhysicalModel at run time
    b.physics(cast(PhysicalModel, TrainModel(p.initial_pos, p.initial_vel)),
              check=_train_physics_check)
    return b.build()


def _train_physics_check(physics: Any) -> list[Violation]:
    if not isinstance(physics, Train):
        raise SpecError(f"the train's physics is a {type(physics).__name__}", field="physics",
                        allowed="roscert.physics.Train")
    return _check_train_physics(physics)
