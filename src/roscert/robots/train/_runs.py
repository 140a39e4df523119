"""Simulated train executions: an exact discrete-event generator, campaigns, counterexamples.

Every run is generated from a **choice sequence** (Hypothesis-style): each free quantity the specs
leave open — a sensor's firing time inside its window, a delivery delay, the controller's send
time, the motor's settle time and ramp — is ``lo + u·(hi − lo)`` for the next ``u ∈ [0, 1]`` (exact
rationals; open ends are kept off by 1/128 of the width). A *strategy* supplies the ``u``\\ s:

* ``nominal`` — ``u = 1/2`` everywhere;
* ``random`` — ``u = k/64`` with ``k`` uniform in ``1..63`` (seeded);
* ``adversarial`` — towards the wall: the alert chain that reverses the train at the far end of
  every window (``u = 1``), later alerts as late as allowed, the motor settling as late as allowed
  with the shortest ramp; with a seed, each choice jitters among the corners next to the extreme
  (``u = 1 − k/64``, ``k < 4``); once a collision happened it turns nominal so the run can end.

Replaying a stored choice sequence reproduces a run exactly; shrinking simplifies the sequence.
Runs are generated *complete*: every message delivered and answered, the velocity settled and the
train outside the alert zones for ``maxDelay`` at the end (``horizon``), and then checked with
``CPS.check`` — the generator is not trusted, the check is.
"""

from __future__ import annotations

import heapq
import math
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import cast

from roscert.cps import CheckReport, Execution
from roscert.errors import InputError, SpecError
from roscert.loe import Event, EventKind, EventRef, Trace, mk_imm_mesg
from roscert.physics import PiecewisePolynomial, Train
from roscert.robots.train._params import TrainParams
from roscert.robots.train._specs import (
    BASEMOTOR,
    MOTOR,
    PSENSOR,
    SWCONTROLLER,
    proxsensor,
    train_cps,
)

Q = Fraction
STRATEGIES = ("nominal", "random", "adversarial")
_EDGE = Q(1, 128)
_MAX_EVENTS = 5000


class RunError(SpecError):
    """The generator could not continue admissibly (the choices painted it into a corner)."""


@dataclass
class _Chooser:
    strategy: str
    rng: random.Random
    script: Sequence[Fraction] | None
    used: list[Fraction] = field(default_factory=list)
    collided: bool = False
    seeded: bool = False

    def u(self, role: str) -> Fraction:
        if self.script is not None:
            i = len(self.used)
            val = self.script[i] if i < len(self.script) else Q(1, 2)
        elif self.strategy == "nominal" or (self.strategy == "adversarial" and self.collided):
            val = Q(1, 2)
        elif self.strategy == "random":
            val = Q(self.rng.randrange(1, 64), 64)
        else:
            # Late alerts and a late, abrupt reversal push the train towards the wall; a seeded
            # run jitters among the corners next to the extreme one.
            extreme = {"ramp": Q(0), "react": Q(1), "sensor": Q(1)}.get(
                role, Q(1) if role.startswith("first") else Q(1, 2))
            if self.seeded:
                k = self.rng.randrange(0, 4)
                extreme = extreme - Q(k, 64) if extreme == 1 else (
                    extreme + Q(k, 64) if extreme == 0 else Q(self.rng.randrange(1, 4), 4))
            val = extreme
        self.used.append(val)
        return val

    def pick(self, lo: Fraction, hi: Fraction, lo_open: bool, hi_open: bool, role: str) -> Fraction:
        if hi < lo or (hi == lo and (lo_open or hi_open)):
            raise RunError(f"no admissible time for {role}: ({lo}, {hi})", field=role,
                           allowed="a non-empty window")
        u = self.u(role)
        a = _EDGE if lo_open else Q(0)
        b = 1 - _EDGE if hi_open else Q(1)
        return lo + (a + u * (b - a)) * (hi - lo)


@dataclass(frozen=True)
class TrainRun:
    """One generated execution: ``params``, the ``execution`` (``Train`` physics + ``Trace``), the
    observation ``horizon`` (seconds), the ``choices`` that reproduce it, and exact facts read off
    the physics: ``max_pos``/``min_pos`` (metres, over ``[0, horizon]``), ``clearance`` (the
    smallest distance from an end of the train to its wall; negative = collision), ``alerts``
    (sensor sends per side) and ``sides_reached`` (the alert zones entered)."""

    params: TrainParams
    strategy: str
    seed: int | None
    execution: Execution
    horizon: Fraction
    choices: tuple[Fraction, ...]
    max_pos: Fraction
    min_pos: Fraction
    clearance: Fraction
    alerts: dict[str, int]
    sides_reached: tuple[str, ...]

    @property
    def collided(self) -> bool:
        """Whether an end of the train reached its wall."""
        return self.clearance <= 0

    @property
    def train_safe(self) -> bool:
        """ROSCoq ``TrainSafe`` on this run: ``|posX| ≤ safe_pos`` throughout."""
        return max(self.max_pos, -self.min_pos) <= self.params.safe_pos

    def check(self) -> CheckReport:
        """``CPS.check`` of this run against the train CPS (a **checked** claim when ok)."""
        return train_cps(self.params, horizon=self.horizon).check(self.execution)

    @property
    def events(self) -> int:
        return len(self.execution.trace)


def _first_at_least(x: PiecewisePolynomial, a: Fraction, level: Fraction, sigma: int
                    ) -> tuple[Fraction, Fraction] | None:
    """A tight rational bracket ``[lo, hi]`` of the first ``t ≥ a`` with ``σ·x(t) ≥ level``."""
    f = x if sigma == 1 else -x
    if f(a) >= level:
        return a, a
    i = f.piece_index(a)
    s = a
    while i < len(f.knots):
        end = f.piece_end(i)
        e = end if end is not None else max(s, f.knots[-1]) + 10_000
        lo_v, hi_v = f.value_range(s, e)
        if hi_v >= level:
            cs = f.coeffs[i]
            k = f.knots[i]
            # rising part: up to the vertex of a concave piece, else the whole piece
            top = e
            if len(cs) == 3 and cs[2] < 0:
                v = k - cs[1] / (2 * cs[2])
                if s < v < e:
                    top = v
            if f(top) < level:
                top = e
            if len(cs) <= 2:
                slope = cs[1] if len(cs) == 2 else Q(0)
                t = s + (level - f(s)) / slope if slope != 0 else top
                return t, t
            lo, hi = s, top
            for _ in range(24):
                mid = (lo + hi) / 2
                if f(mid) >= level:
                    hi = mid
                else:
                    lo = mid
            # widen to a coarse dyadic grid so later event times keep small denominators
            g = 2**20
            lo = max(s, Q(math.floor(lo * g), g))
            hi = Q(math.ceil(hi * g), g)
            return lo, hi
        if end is None:
            return None
        s, i = end, i + 1
    return None


def simulate_run(params: TrainParams, strategy: str = "nominal", *, seed: int | None = None,
                 visits: int = 2, choices: Sequence[Fraction] | None = None) -> TrainRun:
    """Generate one complete execution of the train CPS with ``visits`` alert-zone visits.

    ``strategy`` is ``nominal``, ``random`` or ``adversarial``; ``choices`` replays a stored
    choice sequence instead (missing entries default to 1/2). Raises :class:`RunError` if the
    choices make the run inadmissible.
    """
    if strategy not in STRATEGIES:
        raise InputError(f"unknown strategy {strategy!r}", field="plant",
                         allowed=", ".join(STRATEGIES))
    if visits < 0:
        raise InputError(f"visits must be >= 0, got {visits}", field="visits", allowed=">= 0")
    p = params
    ch = _Chooser(strategy, random.Random(seed), choices, seeded=seed is not None)
    X, s, D, Dn, R = p.threshold, p.speed, p.max_delay, p.net_delay, p.reaction_time
    gap = p.min_gap
    ctl = p.controller_delay()
    vpts: list[tuple[Fraction, Fraction]] = [(Q(0), p.initial_vel)]
    target = p.initial_vel          # the velocity the plan settles at
    settle_at = Q(0)               # when the current transition completes
    # per location: (time, kind, topic, payload, cause)
    evs: dict[str, list[tuple[Fraction, EventKind, object, object, EventRef | None]]] = {}
    heap: list[tuple[Fraction, int, str, object]] = []
    counter = [0]
    last_send: dict[bool, Fraction | None] = {False: None, True: None}
    pending: dict[bool, tuple[int, Fraction] | None] = {False: None, True: None}
    ctl_last, mot_last = Q(0), Q(0)
    rlast: dict[bool, Fraction] = {False: Q(0), True: Q(0)}
    ctl_open: list[tuple[EventRef, Fraction]] = []   # controller receives awaiting their send
    visit_side: list[bool | None] = [None]
    visit_no = [0]
    alerts = {"left": 0, "right": 0}
    reached: list[str] = []
    last_zone = Q(0)

    def pos() -> PiecewisePolynomial:
        return PiecewisePolynomial.piecewise_linear(vpts).integral(p.initial_pos)

    def push(t: Fraction, kind: str, data: object) -> int:
        counter[0] += 1
        heapq.heappush(heap, (t, counter[0], kind, data))
        return counter[0]

    def add(loc: str, t: Fraction, kind: EventKind, topic: object, payload: object,
            cause: EventRef | None) -> EventRef:
        lst = evs.setdefault(loc, [])
        lst.append((t, kind, topic, payload, cause))
        return EventRef(loc, len(lst) - 1)

    def motor_floor() -> Fraction:
        """The next motor receive must be later than this."""
        return mot_last + (R if p.motor_policy == "spacing" else gap)

    def schedule(side: bool, now: Fraction) -> None:
        """Plan the sensor's next send: inside (t*, t* + maxDelay) for the first zone time t*
        not yet covered (ProximitySensor (i)), early enough for the motor's spacing."""
        pending[side] = None
        sigma = 1 if side else -1
        start = max(now, last_send[side] or Q(0))
        br = _first_at_least(pos(), start, X, sigma)
        if br is None:
            return
        first = visit_side[0] is not side
        if first and visit_no[0] >= visits:
            return
        lo, hi = br
        # feasibility: the controller answers one alert at a time, the motor's receives are spaced
        lb = max(hi, (last_send[side] or Q(0)) + gap, gap, ctl_last + gap - Dn,
                 motor_floor() - 2 * Dn - ctl.hi)
        u = ch.pick(lb, lo + D, True, True, "first-sensor" if first else "sensor")
        tok = push(u, "sensor", (side, lo, hi, first))
        pending[side] = (tok, lo)

    for side in (False, True):
        schedule(side, Q(0))
    while heap:
        if sum(len(v) for v in evs.values()) > _MAX_EVENTS:
            raise RunError("run exceeds the event budget", field="events",
                           allowed=f"<= {_MAX_EVENTS}")
        t, tok, kind, data = heapq.heappop(heap)
        if kind == "sensor":
            sdata = cast(tuple[bool, Fraction, Fraction, bool], data)
            side, zhi, first = sdata[0], sdata[2], sdata[3]
            pend = pending[side]
            if pend is None or pend[0] != tok:
                continue   # superseded by a re-plan
            if first:
                visit_side[0] = side
                visit_no[0] += 1
                reached.append("right" if side else "left")
            last_send[side] = t
            last_zone = max(last_zone, zhi)
            alerts["right" if side else "left"] += 1
            sref = add(proxsensor(side), t, EventKind.SEND, PSENSOR, side, None)
            role = "first" if first else "later"
            need = motor_floor()
            r = ch.pick(max(t, ctl_last + gap, rlast[side], need - Dn - ctl.hi), t + Dn,
                        True, True, f"{role}-net1")
            rlast[side] = r
            c = ch.pick(max(r + ctl.lo, r + gap, need - Dn), r + ctl.hi, True, ctl.hi_open,
                        f"{role}-ctrl")
            ctl_last = c
            m = ch.pick(max(c, need), c + Dn, True, True, f"{role}-net2")
            mot_last = m
            push(r, "ctl_recv", (sref, side, c))
            push(m, "motor", (-s if side else s, c))
            schedule(side, t)
            continue
        if kind == "ctl_recv":
            sref, side, c = data  # type: ignore[misc]
            rref = add(SWCONTROLLER, t, EventKind.RECEIVE, PSENSOR, side, sref)
            ctl_open.append((rref, c))
            continue
        # a motor receive: the controller's answer was sent at c
        v_cmd, c_sent = cast(tuple[Fraction, Fraction], data)
        rref, c0 = ctl_open.pop(0)
        if c0 != c_sent:
            raise RunError("controller answers out of order", field="controller",
                           allowed="FIFO answers")
        cref = add(SWCONTROLLER, c_sent, EventKind.SEND, MOTOR, v_cmd, rref)
        add(BASEMOTOR, t, EventKind.RECEIVE, MOTOR, v_cmd, cref)
        vel = PiecewisePolynomial.piecewise_linear(vpts)
        cur = vel(t)
        reacting = t < settle_at
        if p.motor_policy == "restart":
            noop = v_cmd == target and not reacting
        else:
            noop = v_cmd == target   # settled already, or anchored at the first of the run
        if not noop:
            vpts[:] = [pt for pt in vpts if pt[0] < t] + [(t, cur)]
            qt = ch.pick(t, t + R, True, False, "react")
            ramp = ch.pick(Q(0), qt - t, True, False, "ramp")
            if qt - ramp > t:
                vpts.append((qt - ramp, cur))
            vpts.append((qt, v_cmd))
            target, settle_at = v_cmd, qt
            if not ch.collided:
                lo_x, hi_x = pos().value_range(0, qt)
                ch.collided = hi_x + p.half_width >= p.boundary or \
                    lo_x - p.half_width <= -p.boundary
        for side in (False, True):
            pb = pending[side]
            if pb is None or pb[1] >= t:
                schedule(side, t)
    if ctl_open:
        raise RunError("a controller receive was never answered", field="controller",
                       allowed="every alert answered")
    train = Train.from_velocity(PiecewisePolynomial.piecewise_linear(vpts), p.initial_pos)
    trace_events = []
    last_t = Q(0)
    for loc, lst in evs.items():
        for i, (et, ek, topic, payload, cause) in enumerate(lst):
            trace_events.append(Event(loc, i, et, ek, mk_imm_mesg(topic, payload),  # type: ignore[arg-type]
                                      0 if ek is EventKind.SEND else None, cause))
            last_t = max(last_t, et)
    horizon = max(last_t, last_zone + D, settle_at, vpts[-1][0]) + gap
    lo_x, hi_x = train.pos_x.value_range(0, horizon)
    clearance = min(p.boundary - (hi_x + p.half_width), (lo_x - p.half_width) + p.boundary)
    return TrainRun(p, strategy if choices is None else "replay", seed,
                    Execution(train, _reindex(trace_events)), horizon, tuple(ch.used), hi_x,
                    lo_x, clearance, alerts, tuple(reached))


def _reindex(events: list[Event]) -> Trace:
    """Per location, order events by time and number them 0, 1, 2, … (fixing cause links)."""
    by_loc: dict[object, list[Event]] = {}
    for e in events:
        by_loc.setdefault(e.loc, []).append(e)
    remap: dict[EventRef, EventRef] = {}
    for loc, lst in by_loc.items():
        lst.sort(key=lambda e: e.time)
        for i, e in enumerate(lst):
            remap[e.ref] = EventRef(loc, i)
    out = []
    for loc, lst in by_loc.items():
        for i, e in enumerate(lst):
            cause = None if e.cause is None else remap[e.cause]
            out.append(Event(loc, i, e.time, e.kind, e.message, e.start_index, cause))
    return Trace(out)


def campaign(params: TrainParams, strategy: str, runs: int, *, seed: int = 0, visits: int = 2,
             on_run: Callable[[TrainRun], None] | None = None) -> list[TrainRun]:
    """``runs`` runs with ``strategy`` (seeds ``seed, seed+1, …``)."""
    if runs < 1:
        raise InputError(f"runs must be >= 1, got {runs}", field="--runs", allowed="integer >= 1")
    out = []
    for i in range(runs):
        r = simulate_run(params, strategy, seed=seed + i, visits=visits)
        if on_run is not None:
            on_run(r)
        out.append(r)
    return out
