"""Train executions from :mod:`roscert.sim` (the one simulator): runs, campaigns, the adversarial
search and shrunk counterexamples.

* :func:`simulate_run` — one execution of :func:`~roscert.robots.train.train_cps` with a
  ``roscert.sim`` plant (``nominal``, ``random``, ``adversarial``), observed for ``visits`` alert-
  zone visits (:func:`run_horizon`); the sensors send through their ``ZoneAlert`` emission;
* :func:`campaign` — one run per seed (:func:`roscert.sim.simulate_many`);
* :func:`adversarial_search` — :func:`roscert.sim.search_extreme` pushing ``max |posX|`` up,
  every run ``CPS.check``-ed (the **tested** label);
* :func:`find_counterexample` — the search pushing the clearance to the wall down; a colliding
  run is recorded as a :class:`roscert.sim.Schedule` and minimised with :func:`roscert.sim.shrink`
  (every candidate replayed and ``CPS.check``-ed).

Nothing here is trusted: every run is checked against the CPS by ``CPS.check``.
"""

from __future__ import annotations

import functools
from collections.abc import Hashable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from roscert.agents import EnvelopePhase
from roscert.cps import CheckReport, Execution
from roscert.errors import InputError
from roscert.physics import PiecewisePolynomial
from roscert.robots.train._params import TrainParams
from roscert.robots.train._program import PSENSOR
from roscert.robots.train._specs import LEFT, RIGHT, proxsensor, train_cps
from roscert.sim import (
    AdversarialPlant,
    NominalPlant,
    Objective,
    Schedule,
    ShrinkResult,
    make_plant,
    search_extreme,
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


def simulate_run(params: TrainParams, plant: str = "nominal", *, seed: int | None = None,
                 visits: int = 2) -> TrainRun:
    """One execution of the train CPS by :func:`roscert.sim.simulate` with the registered
    ``plant``, observed for ``visits`` zone visits (:func:`run_horizon`). May raise
    :class:`roscert.sim.InfeasibleRun` when the specs leave the plant's choice no room."""
    if plant not in STRATEGIES:
        raise InputError(f"unknown plant {plant!r}", field="plant", allowed=", ".join(STRATEGIES))
    h = run_horizon(params, visits)
    ex = simulate(train_cps(params, horizon=h), make_plant(plant, seed=seed), horizon=h)
    return TrainRun.of(params, ex, h, plant, seed)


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


@dataclass
class SearchCampaign:
    """An adversarial campaign (:func:`adversarial_search`): ``runs`` simulations, each checked;
    ``violations`` of them failed ``CPS.check``, collided or broke ``TrainSafe``;
    ``infeasible`` were skipped by the search; ``best`` is the run with the largest ``|posX|``;
    ``strategy`` says how the runs were chosen (a **tested** claim)."""

    runs: int
    violations: int
    infeasible: int
    best: TrainRun
    strategy: str


def adversarial_search(params: TrainParams, budget: int, *, seed: int = 0, visits: int = 2
                       ) -> SearchCampaign:
    """:func:`roscert.sim.search_extreme` maximising ``max |posX|`` over ``budget`` simulations
    from the late corner (:data:`LATE`), every simulated run ``CPS.check``-ed and counted."""
    h = run_horizon(params, visits)
    cps = train_cps(params, horizon=h)
    bad = [0]

    def value(ex: Execution) -> Fraction:
        r = TrainRun.of(params, ex, h, "adversarial")
        if r.collided or not r.train_safe or not cps.check(ex).ok:
            bad[0] += 1
        return r.max_abs_pos

    res = search_extreme(cps, value, budget, seed, objective=LATE, horizon=h, check=False)
    best = TrainRun.of(params, res.execution, h, "adversarial", res.plant_seed)
    return SearchCampaign(res.evaluations - res.infeasible, bad[0], res.infeasible, best,
                          f"roscert.sim.search_extreme: adversarial corners from late timing, "
                          f"coordinate ascent on max |posX|, seed {seed}")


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


def _schedule_base(overrides: dict[Any, int], seed: int) -> _ScheduleBase:
    return _ScheduleBase(AdversarialPlant(Objective(overrides=overrides), seed=seed))


@dataclass
class Counterexample:
    """A run that passes ``CPS.check`` and collides, shrunk: the ``run``, the minimised
    ``schedule`` (the time choices that differ from the nominal plant's; replay it with
    ``schedule.replay()``), the ``shrink`` statistics, and the search's ``evaluations``."""

    run: TrainRun
    schedule: Schedule
    shrink: ShrinkResult[Any]
    evaluations: int

    @property
    def steps(self) -> int:
        return self.shrink.steps


def find_counterexample(params: TrainParams, *, search_budget: int = 16,
                        shrink_budget: int = 80, seed: int = 0) -> Counterexample | None:
    """A checked, colliding run of the train CPS, shrunk; ``None`` if the search finds none.

    :func:`roscert.sim.search_extreme` (``search_budget`` simulations from :data:`LATE`) pushes
    the clearance down over one zone visit; a colliding best run is re-recorded as a
    :class:`roscert.sim.Schedule` over :class:`_ScheduleBase` and minimised with
    :func:`roscert.sim.shrink` (``shrink_budget`` replays, each one ``CPS.check``-ed).
    """
    h = run_horizon(params, 1)
    cps = train_cps(params, horizon=h)

    def clearance(ex: Execution) -> Fraction:
        return TrainRun.of(params, ex, h, "adversarial").clearance

    res = search_extreme(cps, clearance, search_budget, seed, objective=LATE, maximize=False,
                         horizon=h, check=False)
    if res.value > 0 or not cps.check(res.execution).ok:
        return None
    best = AdversarialPlant(Objective(LATE.signals, LATE.timing, res.overrides),
                            seed=res.plant_seed)
    base = functools.partial(_schedule_base, dict(res.overrides), res.plant_seed)
    sched, _ = Schedule.of(cps, best, horizon=h, base=base)

    def still_fails(ex: Execution) -> bool:
        return clearance(ex) <= 0 and cps.check(ex).ok

    try:
        sh = shrink(sched, still_fails, budget=shrink_budget)
    except InputError:
        return None   # the recorded schedule does not replay the collision
    assert sh.execution is not None
    run = TrainRun.of(params, sh.execution, h, "schedule (shrunk)", res.plant_seed)
    return Counterexample(run, sh.value, sh, res.evaluations)
