"""Exact worst-case excursion of the ROSCoq train (spec §3) by reachability over event-time intervals.

The train's dynamics are ``posX' = velX`` with ``velX`` piecewise linear, so every bound below is an
exact rational: no rounding happens anywhere.

**The visit lemma** (the argument this module computes; ``docs/train.md`` spells it out). Call
``X = boundary − hwidth − alertDist`` the *threshold*: the right sensor's view
``d = rboundary − rEndPos`` is ``≤ alertDist`` exactly when ``posX ≥ X``. Suppose the train reaches
``posX = X`` at time ``te`` with ``velX = +speed`` and no command other than ``+speed`` pending.

1. ``ProximitySensor`` (i) at ``t = te``: a ``PSENSOR`` send in ``(te, te + maxDelay)``;
2. network (``accDelDelay δ ⇔ δ < 1``, ``globalCausal`` ``δ > 0``): the controller receives it
   within ``(0, netDelay)``;
3. controller timing (one of the three readings of findings item 4, given as a :class:`Delay`):
   it sends ``−speed`` (``SwControllerProgram``);
4. network: the motor receives it within ``(0, netDelay)``;
5. ``SlowMotorQ`` with the motor policy ``spacing`` (``reactionTime < minGap`` on the motor's
   receives) or ``ignore_repeats``: the reaction window ``[tm, tm + reactionTime]`` is not
   restarted, so ``velX = −speed`` from some ``qt ≤ tm + reactionTime`` on, and in between
   ``velX`` is between ``+speed`` and ``−speed`` (this is ``velPos``, derived, not assumed).

Later alerts of the same visit only send ``−speed`` again, a no-op. ``+speed`` is only sent after a
left alert, which needs ``posX ≤ −X``; the *separation* hypothesis ``2X / speed ≥ latency +
reactionTime`` makes every command of one visit arrive and settle before the next zone is
entered, so the next visit starts in the mirror image of the same state. Induction over visits
gives the bound for every time.

The reachable set of one visit is computed by propagating the event-time intervals of steps 1–4
(sums of intervals, keeping which end points are open), giving the motor's command time interval,
then asking the motor spec's own :class:`~roscert.agents.VelocityEnvelope` for the tube of
admissible ``velX`` and integrating its upper face exactly. With the ``restart`` policy (the motor
spec taken literally, no spacing — findings item 3) a sensor that keeps firing keeps the old
velocity admissible, so the excursion is unbounded.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Literal

from roscert.agents import EnvelopePhase, QInterval, VelocityEnvelope
from roscert.errors import AssumptionError, InputError
from roscert.loe import interval_empty

MotorPolicy = Literal["spacing", "ignore_repeats", "restart"]
MOTOR_POLICIES: tuple[MotorPolicy, ...] = ("spacing", "ignore_repeats", "restart")


@dataclass(frozen=True, slots=True)
class Delay:
    """The admissible delay of one step of the alert chain, seconds: ``lo`` to ``hi`` with each
    end open or closed (``lo_open``/``hi_open``); ``name`` and ``spec`` say which spec gives it."""

    name: str
    spec: str
    lo: Fraction
    hi: Fraction
    lo_open: bool
    hi_open: bool

    def __post_init__(self) -> None:
        if self.lo < 0 or interval_empty(self.lo, self.hi, self.lo_open, self.hi_open):
            raise InputError(f"delay {self.name!r}: empty or negative interval "
                             f"{self.render()}", field=self.name,
                             allowed="0 <= lo <= hi, non-empty")

    def render(self) -> str:
        return (f"{'(' if self.lo_open else '['}{self.lo}, {self.hi}"
                f"{')' if self.hi_open else ']'}")

    def plus(self, other: Delay, name: str) -> Delay:
        """The interval of the sum of two independent delays (Minkowski sum, openness kept)."""
        return Delay(name, f"{self.spec} + {other.spec}", self.lo + other.lo, self.hi + other.hi,
                     self.lo_open or other.lo_open, self.hi_open or other.hi_open)


@dataclass(frozen=True, slots=True)
class TrainSafetyModel:
    """The train CPS's numbers as the verifier needs them (metres, seconds, m/s; exact).

    ``speed`` (``speed``), ``half_width`` (``hwidth``), ``boundary`` (``boundary``, walls at
    ``±boundary``), ``alert_dist`` (``alertDist``), ``sensor_delay`` (``maxDelay``), ``net_delay``
    (the bound in ``accDelDelay δ ⇔ δ < netDelay``), ``controller`` (the send delay after the
    controller's receive, one of the three readings), ``reaction_time`` (``reactionTime``),
    ``initial_pos``/``initial_vel`` (``initialPos``/``initialVel``), ``motor_policy`` and
    ``safe_pos`` (the spec's absolute bound of ``TrainSafe``, 95).
    """

    speed: Fraction
    half_width: Fraction
    boundary: Fraction
    alert_dist: Fraction
    sensor_delay: Fraction
    net_delay: Fraction
    controller: Delay
    reaction_time: Fraction
    initial_pos: Fraction
    initial_vel: Fraction
    motor_policy: MotorPolicy
    safe_pos: Fraction

    @property
    def threshold(self) -> Fraction:
        """``X = boundary − hwidth − alertDist``: ``posX ≥ X`` is the right alert zone."""
        return self.boundary - self.half_width - self.alert_dist

    def controller_stage(self) -> Delay:
        """The controller's send delay after its receive of the visit's first alert, seconds:
        its timing reading, capped by one message at a time. While the train is in the zone the
        sensor sends again less than ``maxDelay`` after that alert (``ProximitySensor`` (i) at
        the first send's time), the controller receives it less than ``netDelay`` later (FIFO:
        after the first), and the answer to the first precedes that receive (``SwSemantics``'
        blocks): so the answer comes less than ``maxDelay + netDelay`` after the first receive."""
        c = self.controller
        cap = self.sensor_delay + self.net_delay
        if c.hi < cap or (c.hi == cap and c.hi_open):
            return c
        if c.lo >= cap:
            raise AssumptionError(
                f"the controller answers at least {c.lo} s after a receive, but one message at a "
                f"time needs the answer within maxDelay + netDelay = {cap} s (the specs admit no "
                f"run once the train reaches an alert zone)", field="controller_timing",
                allowed=f"an earliest answer < {cap} s after the receive")
        return Delay(c.name, f"{c.spec}, answered before the next alert's receive (one message "
                     f"at a time): < maxDelay + netDelay", c.lo, cap, c.lo_open, True)

    def stages(self) -> tuple[Delay, ...]:
        """The four delays from zone entry to the motor's receive, in causal order."""
        return (
            Delay("sensor", "ProximitySensor (i): t < eTime < t + maxDelay", Fraction(0),
                  self.sensor_delay, True, True),
            Delay("net_sensor_controller", "accDelDelay δ < netDelay, globalCausal δ > 0",
                  Fraction(0), self.net_delay, True, True),
            self.controller_stage(),
            Delay("net_controller_motor", "accDelDelay δ < netDelay, globalCausal δ > 0",
                  Fraction(0), self.net_delay, True, True),
        )

    def command_latency(self) -> Delay:
        """The interval of ``tm − te``: zone entry to the motor's receive of the reversal."""
        st = self.stages()
        acc = st[0]
        for d in st[1:]:
            acc = acc.plus(d, "command_latency")
        return acc

    def check_hypotheses(self) -> None:
        """Raise :class:`~roscert.errors.AssumptionError` naming the field when a hypothesis of the
        visit lemma fails (each is exact)."""
        if self.speed <= 0:
            raise AssumptionError(f"speed must be > 0, got {self.speed}", field="speed",
                                  allowed="rational > 0 (m/s)")
        if self.threshold <= 0:
            raise AssumptionError(
                f"alert zones overlap: boundary − half_width − alert_dist = {self.threshold}",
                field="alert_dist", allowed=f"0 <= alert_dist < {self.boundary - self.half_width}")
        if not abs(self.initial_pos) < self.threshold:
            raise AssumptionError(
                f"initial_pos {self.initial_pos} is inside an alert zone", field="initial_pos",
                allowed=f"-{self.threshold} < initial_pos < {self.threshold}")
        if self.initial_vel not in (self.speed, -self.speed, 0):
            raise AssumptionError(f"initial_vel must be one of ±speed or 0, got {self.initial_vel}",
                                  field="initial_vel", allowed=f"{-self.speed}, 0 or {self.speed}")
        settle = self.command_latency().hi + self.reaction_time
        if 2 * self.threshold < self.speed * settle:
            raise AssumptionError(
                f"zones too close: crossing takes {2 * self.threshold / self.speed} s but a "
                f"reversal takes up to {settle} s to settle", field="boundary",
                allowed=f"2·(boundary − half_width − alert_dist)/speed >= {settle}")


@dataclass(frozen=True, slots=True)
class Excursion:
    """The exact worst case of one alert-zone visit (and, by the visit lemma, of every time).

    ``sup_pos`` is the supremum of ``posX`` (``None`` = unbounded); by symmetry ``−sup_pos`` is
    the infimum. ``attained`` says whether some admissible run reaches it (never when a delay end
    is open or ``reactionTime > 0``: ``velX`` is continuous, so it cannot drop from ``+speed`` to
    ``−speed`` instantly). ``clearance`` is ``boundary − (sup_pos + hwidth)``: the infimum over all
    admissible runs of the distance from the train's end to the wall (metres). ``latency`` is the
    entry-to-motor-receive interval, ``stages`` its parts, ``envelope`` the motor's tube used.
    """

    sup_pos: Fraction | None
    attained: bool
    clearance: Fraction | None
    latency: Delay
    stages: tuple[Delay, ...]
    envelope: VelocityEnvelope | None
    peak_time: Fraction | None

    @property
    def collision_possible(self) -> bool:
        """Whether some admissible run brings the train's end to (or beyond) a wall."""
        return self.clearance is None or self.clearance < 0 or (
            self.clearance == 0 and self.attained)


def worst_case_excursion(model: TrainSafetyModel) -> Excursion:
    """The exact worst-case excursion of ``model`` (see the module doc for the argument)."""
    model.check_hypotheses()
    lat = model.command_latency()
    stages = model.stages()
    if model.motor_policy == "restart":
        # Every further alert restarts the window with velX(tm) = +speed admissible, and the
        # sensor keeps alerting while posX ≥ X, so +speed stays admissible up to the wall.
        return Excursion(None, True, None, lat, stages, None, None)
    s = model.speed
    motor_cmd = QInterval(lat.lo, lat.hi)   # closure; openness is tracked in ``lat``
    env = VelocityEnvelope("velX", QInterval.point(s), (
        EnvelopePhase(motor_cmd, None, QInterval.point(s), -s, Fraction(0), model.reaction_time),))
    # velX's upper face is constant between breakpoints; ∫ of it from entry is maximal at one.
    pts = env.breakpoints()
    x = model.threshold
    best, best_t = x, Fraction(0)
    for a, b in zip(pts, pts[1:], strict=False):
        x += env.bounds_at((a + b) / 2).hi * (b - a)
        if x > best:
            best, best_t = x, b
    if env.bounds_at(pts[-1] + 1).hi > 0:
        # cannot happen for a motor commanded to −speed; kept as a guard of the argument
        return Excursion(None, True, None, lat, stages, env, None)
    attained = not lat.hi_open and model.reaction_time == 0
    return Excursion(best, attained, model.boundary - model.half_width - best, lat, stages, env,
                     best_t)
