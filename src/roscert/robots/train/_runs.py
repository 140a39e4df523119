"""Train executions from :mod:`roscert.sim` (the one simulator): runs, campaigns, the adversarial
search and shrunk counterexamples.

* :func:`simulate_run` — one execution of :func:`~roscert.robots.train.train_cps` with a
  ``roscert.sim`` plant (``nominal``, ``random``, ``adversarial``), observed for ``visits`` alert-
  zone visits (:func:`run_horizon`); the sensors send through their ``ZoneAlert`` emission;
* :func:`campaign` — one run per seed (:func:`roscert.sim.simulate_many`);
* :func:`adversarial_search` — :func:`roscert.sim.falsify` pushing ``max |posX|`` up from the
  proof's worst cases (:func:`proof_seeds`), every run ``CPS.check``-ed (the **tested** label);
* :func:`find_counterexample` — the same search pushing the clearance to the wall (or
  ``TrainSafe``'s margin) down; a failing run is recorded as a :class:`roscert.sim.Schedule` and minimised with :func:`roscert.sim.shrink`
  (every candidate replayed and ``CPS.check``-ed).

Nothing here is trusted: every run is checked against the CPS by ``CPS.check``.
"""

from __future__ import annotations

import functools
from collections.abc import Hashable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal

from roscert.agents import EnvelopePhase
from roscert.cps import CheckReport, Execution
from roscert.errors import InputError
from roscert.physics import PiecewisePolynomial
from roscert.robots.train._params import TrainParams
from roscert.robots.train._program import PSENSOR
from roscert.robots.train._specs import LEFT, RIGHT, proxsensor, train_cps
from roscert.sim import (
    AdversarialPlant,
    InfeasibleRun,
    NominalPlant,
    Objective,
    Plant,
    Schedule,
    Seed,
    ShrinkResult,
    Simulator,
    falsify,
    make_plant,
    resolution_for,
    shrink,
    simulate,
    simulate_many,
)

Q = Fraction
STRATEGIES = ("nominal", "random", "adversarial")
"""The :mod:`roscert.sim` plants a train run can use."""

LATE = Objective(timing=1)
"""The adversary's starting corner for the train: every delay, jitter and sensor send as late as
its window allows (the velocity's bang-bang signs are left to the search)."""


def run_horizon(params: TrainParams, visits: int) -> Fraction:
    """The observation horizon (seconds) of a run with ``visits`` alert-zone visits: half-way
    between the latest end of visit ``visits`` and the earliest start of the next one, so the
    train is cruising between the zones then, whatever the plant chose.

    A visit lasts at most ``2·latency + reactionTime`` from zone entry (in at ``speed`` until the
    reversal arrives, a reaction window, out again); crossing from one zone to the other takes at
    least ``2X/speed``. Raises :class:`InputError` when ``visits`` is negative or so large that
    the bounds overlap.
    """
    if visits < 0:
        raise InputError(f"visits must be >= 0, got {visits}", field="visits", allowed=">= 0")
    p = params
    lat = p.safety_model().command_latency().hi
    turn = 2 * lat + p.reaction_time
    cross = 2 * p.threshold / p.speed
    if p.initial_vel == 0 or visits == 0:
        return cross   # nothing is bound to happen; observe one crossing time
    first = (p.threshold - p.initial_pos * (1 if p.initial_vel > 0 else -1)) / p.speed
    last_exit = first + (visits - 1) * (cross + turn) + turn
    next_entry = first + visits * cross
    if last_exit >= next_entry:
        raise InputError(f"{visits} visits: visit {visits} may last until {last_exit} s, after "
                         f"visit {visits + 1} may start ({next_entry} s)", field="visits",
                         allowed=f"visits with visits·{turn} < {cross}")
    return (last_exit + next_entry) / 2


@dataclass(frozen=True)
class TrainRun:
    """One simulated execution and exact facts read off it: ``params``, the ``plant`` name and
    ``seed``, the ``execution`` (``Train`` physics + ``Trace``), the sensors' ``horizon``
    (seconds), ``end`` (the last event plus ``reactionTime``: the velocity is settled after it),
    ``max_pos``/``min_pos`` (metres, ``posX`` over ``[0, end]``), ``clearance`` (the smallest
    distance from an end of the train to its wall; ``<= 0`` = collision), ``alerts`` (sensor sends
    per side) and ``sides_reached`` (alert zones whose sensor sent, in order)."""

    params: TrainParams
    plant: str
    seed: int | None
    execution: Execution
    horizon: Fraction
    end: Fraction
    max_pos: Fraction
    min_pos: Fraction
    clearance: Fraction
    alerts: dict[str, int]
    sides_reached: tuple[str, ...]

    @staticmethod
    def of(params: TrainParams, execution: Execution, horizon: Fraction, plant: str,
           seed: int | None = None) -> TrainRun:
        """Measure ``execution`` (a run of ``train_cps(params, horizon=horizon)``)."""
        p = params
        trace = execution.trace
        last = max((e.time for e in trace), default=Q(0))
        end = max(horizon, last + p.reaction_time)
        pos: PiecewisePolynomial = execution.physics.pos_x
        lo, hi = pos.value_range(0, end)
        clearance = min(p.boundary - (hi + p.half_width), (lo - p.half_width) + p.boundary)
        alerts: dict[str, int] = {}
        first: list[tuple[Fraction, str]] = []
        for side, name in ((LEFT, "left"), (RIGHT, "right")):
            sends = [e for e in trace.at(proxsensor(side))
                     if e.is_send and e.message.topic == PSENSOR]
            alerts[name] = len(sends)
            if sends:
                first.append((sends[0].time, name))
        return TrainRun(p, plant, seed, execution, horizon, end, hi, lo, clearance, alerts,
                        tuple(n for _, n in sorted(first)))

    @property
    def collided(self) -> bool:
        """Whether an end of the train reached its wall."""
        return self.clearance <= 0

    @property
    def train_safe(self) -> bool:
        """ROSCoq ``TrainSafe`` on this run: ``|posX| ≤ safe_pos`` throughout."""
        return max(self.max_pos, -self.min_pos) <= self.params.safe_pos

    @property
    def max_abs_pos(self) -> Fraction:
        """``max |posX|`` over the run (metres)."""
        return max(self.max_pos, -self.min_pos)

    def check(self) -> CheckReport:
        """``CPS.check`` of this run against the train CPS (a **checked** claim when ok)."""
        return train_cps(self.params, horizon=self.horizon).check(self.execution)

    @property
    def events(self) -> int:
        return len(self.execution.trace)


def simulate_run(params: TrainParams, plant: str | Plant = "nominal", *,
                 seed: int | None = None, visits: int = 2) -> TrainRun:
    """One execution of the train CPS by :func:`roscert.sim.simulate` with the registered
    ``plant`` (or a :class:`roscert.sim.Plant`), observed for ``visits`` zone visits
    (:func:`run_horizon`). May raise :class:`roscert.sim.InfeasibleRun` when the specs leave the
    plant's choice no room."""
    if isinstance(plant, str) and plant not in STRATEGIES:
        raise InputError(f"unknown plant {plant!r}", field="plant", allowed=", ".join(STRATEGIES))
    h = run_horizon(params, visits)
    pl = make_plant(plant, seed=seed) if isinstance(plant, str) else plant
    ex = simulate(train_cps(params, horizon=h), pl, horizon=h)
    return TrainRun.of(params, ex, h, pl.name, seed)


@dataclass
class SpacingPlant:
    """A witness plant for ``motor_policy = "spacing"`` (the motor's receives more than
    ``reactionTime`` apart): sensors send as late as their windows allow (alerts almost
    ``maxDelay`` apart) and the ``n``-th delivery on a link takes ``lo + (n + 1)·w/steps``
    (``w`` its width, capped one step inside), so the delays grow from alert to alert and the
    motor's commands arrive more than ``maxDelay`` apart; everything else is nominal."""

    params: TrainParams
    steps: int = 64
    name: str = "spacing witness (late alerts, growing delays)"
    nominal: NominalPlant = field(default_factory=NominalPlant)

    @property
    def time_grid(self) -> int:
        return self.steps * 2

    def choose_time(self, kind: str, key: tuple[Hashable, ...], lo: Fraction, hi: Fraction,
                    lo_open: bool = False, hi_open: bool = False) -> Fraction:
        w = hi - lo
        if kind == "emission":
            return hi - w / self.steps if hi_open else hi
        if kind == "delivery":
            n = key[-1]
            k = min(int(n) + 1 if isinstance(n, int) else 1, self.steps - 1)
            return lo + w * k / self.steps
        return self.nominal.choose_time(kind, key, lo, hi, lo_open, hi_open)

    def actuate(self, key: tuple[Hashable, ...], signal: str, phase: EnvelopePhase,
                before: Fraction) -> PiecewisePolynomial:
        return self.nominal.actuate(key, signal, phase, before)


def campaign(params: TrainParams, plant: str, runs: int, *, seed: int = 0, visits: int = 2
             ) -> list[TrainRun]:
    """``runs`` runs with ``plant`` and seeds ``seed, seed+1, …`` (:func:`roscert.sim.simulate_many`:
    each run depends on its seed only)."""
    if runs < 1:
        raise InputError(f"runs must be >= 1, got {runs}", field="--runs", allowed="integer >= 1")
    if plant not in STRATEGIES:
        raise InputError(f"unknown plant {plant!r}", field="plant", allowed=", ".join(STRATEGIES))
    h = run_horizon(params, visits)
    seeds = range(seed, seed + runs)
    exs = simulate_many(train_cps(params, horizon=h), plant, seeds, horizon=h)
    return [TrainRun.of(params, ex, h, plant, s) for ex, s in zip(exs, seeds, strict=True)]


Goal = Literal["wall", "TrainSafe"]
"""What a counterexample breaks: ``"wall"`` — an end of the train reaches its wall;
``"TrainSafe"`` — ``|posX| > safe_pos`` (ROSCoq's ``TrainSafe``)."""


def _margin(params: TrainParams, run: TrainRun, goal: Goal) -> Fraction:
    """How far ``run`` is from breaking ``goal`` (metres; ``< 0``: broken). The wall is reached
    at clearance ``0``, so its margin is shifted by a tiny amount to make ``0`` count."""
    if goal == "wall":
        return run.clearance if run.clearance > 0 else run.clearance - Q(1, 10**9)
    return params.safe_pos - run.max_abs_pos


def proof_seeds(params: TrainParams, goal: Goal, *, seeds: int = 2) -> list[Seed]:
    """The proof's worst cases as :class:`roscert.sim.Seed` s (``docs/train.md``, Refutation):

    1. the corner the reachability integrates: every sensor send, delivery and controller answer
       as late as its window allows, and the motor holding the old velocity for its whole
       reaction time before it switches (``changesTo``'s extreme, ``velX`` pushed up); the grid
       is fine enough that stepping inside the open ends loses at most a quarter of the amount
       by which the proved bound passes the limit (:func:`roscert.sim.resolution_for`);
    2. the motor policy's worst behaviour: under ``restart`` every alert restarts the window, so
       alerts as early and as often as ``minGap`` allows keep the old velocity admissible;
    3. random corners of the timing (``seeds`` of them) with the motor held, for the search.
    """
    p = params
    model = p.safety_model()
    lat = model.command_latency()
    limit = p.boundary - p.half_width if goal == "wall" else p.safe_pos
    from roscert.verify import worst_case_excursion

    exc = worst_case_excursion(model)
    margin = Q(1) if exc.sup_pos is None else exc.sup_pos - limit
    width = (lat.hi + p.reaction_time + p.max_delay) * p.speed
    res = resolution_for(width, margin)
    held = {"vel_x": 1}   # the model signal the motor drives (velX)
    # a switch much shorter than the time grid: a hold then survives the drift of the grid
    jump = 16 * res
    out = [Seed("every delay late, the motor holding its velocity for the whole reaction time",
                Objective(held, timing=1), res, jump)]
    if p.motor_policy == "restart":
        out.append(Seed("restart: alerts as often as minGap allows, each restarting the hold",
                        Objective(held, timing=-1), res, jump))
    out += [Seed(f"random timing corners (seed {k}), the motor holding", Objective(held),
                 res, jump, k) for k in range(seeds)]
    return out


@dataclass
class SearchCampaign:
    """An adversarial campaign (:func:`adversarial_search`): ``runs`` simulations, each checked;
    ``violations`` of them failed ``CPS.check``, collided or broke ``TrainSafe``;
    ``infeasible`` had no admissible time for some event (``notes`` says why) and were skipped;
    ``best`` is the run with the largest ``|posX|`` (``None`` when every run was infeasible);
    ``strategy`` says how the runs were chosen (a **tested** claim)."""

    runs: int
    violations: int
    infeasible: int
    best: TrainRun | None
    strategy: str
    notes: tuple[str, ...] = ()


def adversarial_search(params: TrainParams, budget: int, *, seed: int = 0, visits: int = 2
                       ) -> SearchCampaign:
    """:func:`roscert.sim.falsify` pushing ``max |posX|`` up over ``budget`` simulations from the
    proof's worst cases (:func:`proof_seeds`), every simulated run ``CPS.check``-ed and counted.
    Infeasible runs are an outcome (counted in ``infeasible``), never an exception."""
    h = run_horizon(params, visits)
    cps = train_cps(params, horizon=h)
    bad = [0]
    failed = Q(10**9)   # the value of a run that fails CPS.check: never the best

    def value(ex: Execution) -> Fraction:
        # every run is checked here once (falsify's own check is switched off)
        r = TrainRun.of(params, ex, h, "adversarial")
        ok = cps.check(ex).ok
        if r.collided or not r.train_safe or not ok:
            bad[0] += 1
        return -r.max_abs_pos if ok else failed

    seeds = proof_seeds(params, "TrainSafe", seeds=2 + seed)
    res = falsify(cps, value, seeds, budget=max(budget, 1), horizon=h, target=None, check=False)
    best = None if res.worst is None or res.worst_value == failed else TrainRun.of(
        params, res.worst, h, "adversarial", None if res.seed is None else res.seed.seed)
    return SearchCampaign(res.evaluations - res.infeasible, bad[0], res.infeasible, best,
                          f"roscert.sim.falsify: the proof's worst corners (late timing, the motor "
                          f"holding), then coordinate search on max |posX|, seed {seed}",
                          tuple(res.notes))


@dataclass
class _ScheduleBase:
    """The base plant of the train's counterexample schedules: a time the schedule does not fix
    is the nominal plant's (midpoints), so a shrunk schedule keeps only the choices that matter;
    velocity signals are the adversary's, with the signs the search found (``changesTo``'s
    extreme: hold the old velocity for the whole reaction time, then switch)."""

    signals: AdversarialPlant
    times: NominalPlant = field(default_factory=NominalPlant)
    name: str = "nominal times, adversarial signals"

    @property
    def time_grid(self) -> int:
        # the recorded adversarial times are on the adversary's grid
        return self.signals.resolution

    def choose_time(self, kind: str, key: tuple[Hashable, ...], lo: Fraction, hi: Fraction,
                    lo_open: bool = False, hi_open: bool = False) -> Fraction:
        return self.times.choose_time(kind, key, lo, hi, lo_open, hi_open)

    def actuate(self, key: tuple[Hashable, ...], signal: str, phase: EnvelopePhase,
                before: Fraction) -> PiecewisePolynomial:
        return self.signals.actuate(key, signal, phase, before)


def _schedule_base(seed: Seed, overrides: dict[Any, int]) -> _ScheduleBase:
    return _ScheduleBase(seed.plant(overrides))


@dataclass
class Counterexample:
    """A run that passes ``CPS.check`` and breaks ``goal`` (:data:`Goal`), shrunk: the ``run``,
    the minimised ``schedule`` (the time choices that differ from the nominal plant's; replay it
    with ``schedule.replay()``), the ``shrink`` statistics, the search's ``evaluations`` and the
    ``seed`` (the proof's worst case) it started from."""

    run: TrainRun
    schedule: Schedule
    shrink: ShrinkResult[Any]
    evaluations: int
    goal: Goal = "wall"
    seed: str = ""
    seconds: float = 0.0

    @property
    def steps(self) -> int:
        return self.shrink.steps


def find_counterexample(params: TrainParams, *, goal: Goal = "wall", search_budget: int = 24,
                        shrink_budget: int = 80, seed: int = 0, seconds: float = 20.0
                        ) -> Counterexample | None:
    """A checked run of the train CPS that breaks ``goal``, shrunk; ``None`` if none is found.

    :func:`roscert.sim.falsify` (``search_budget`` simulations, at most ``seconds``) starts from
    the proof's worst cases (:func:`proof_seeds`) over one zone visit; a failing run is
    re-recorded as a :class:`roscert.sim.Schedule` over :class:`_ScheduleBase` and minimised with
    :func:`roscert.sim.shrink` (``shrink_budget`` replays, each one ``CPS.check``-ed). Infeasible
    runs are skipped, never raised.
    """
    h = run_horizon(params, 1)
    cps = train_cps(params, horizon=h)

    def margin(ex: Execution) -> Fraction:
        return _margin(params, TrainRun.of(params, ex, h, "adversarial"), goal)

    res = falsify(cps, margin, proof_seeds(params, goal, seeds=2 + seed), budget=search_budget,
                  seconds=seconds, horizon=h)
    if res.execution is None or res.seed is None:
        return None
    # the shortest observation that keeps the failure: the same choices (decisions are keyed,
    # so a shorter horizon only drops the sensor sends after it), horizons doubling from 4 s
    # after the first alert — a shorter run shrinks faster (restart: 344 events -> ~100)
    first = min((e.time for e in res.execution.trace if e.is_send and e.message.topic == PSENSOR),
                default=h)
    k = 2
    while first + 2**k < h:
        hk = first + 2**k
        cps_k = train_cps(params, horizon=hk)
        try:
            ex_k = Simulator(cps_k, res.seed.plant(res.overrides), horizon=hk).run()
        except InfeasibleRun:
            ex_k = None
        if ex_k is not None and _margin(params, TrainRun.of(params, ex_k, hk, "adversarial"),
                                        goal) < 0 and cps_k.check(ex_k).ok:
            h, cps = hk, cps_k
            break
        k += 1

    def margin_h(ex: Execution) -> Fraction:
        return _margin(params, TrainRun.of(params, ex, h, "adversarial"), goal)

    base = functools.partial(_schedule_base, res.seed, dict(res.overrides))
    sched, ex = Schedule.of(cps, res.seed.plant(res.overrides), horizon=h, base=base)

    def still_fails(ex: Execution) -> bool:
        return margin_h(ex) < 0 and cps.check(ex).ok

    try:
        sh = shrink(sched, still_fails, budget=shrink_budget)
        assert sh.execution is not None
        run = TrainRun.of(params, sh.execution, h, "schedule (shrunk)", res.seed.seed)
        out = Counterexample(run, sh.value, sh, res.evaluations, goal, res.seed.name)
    except InputError:
        return None   # the recorded schedule does not replay the failure
    out.seconds = res.seconds
    return out
