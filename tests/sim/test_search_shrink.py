"""Adversarial search over the adversary's recorded decisions, and Hypothesis-style shrinking of
failing schedules and choice sequences."""

from __future__ import annotations

from fractions import Fraction as F

import pytest

from conftest import PONG, ping_pong, robot_cps
from roscert.cps import Execution, ExternalSend
from roscert.errors import InputError
from roscert.loe import EventKind, mk_imm_mesg
from roscert.sim import (
    AdversarialPlant,
    Objective,
    RandomPlant,
    Schedule,
    SchedulePlant,
    search_extreme,
    shrink,
    simplest_between,
    simulate,
)


def _delay_skew(ex: Execution) -> F:
    """Σ delivery delays A→B − Σ delays B→A: the best run is late one way and early the other,
    which no uniform timing direction achieves."""
    total = F(0)
    for loc, sign in (("B", 1), ("A", -1)):
        for e in ex.trace.at(loc):
            if e.kind is EventKind.RECEIVE and e.cause.loc != "ext":
                total += sign * (e.time - ex.trace.get(e.cause).time)
    return total


def test_search_beats_the_plain_adversary_and_replays() -> None:
    cps = ping_pong(limit=6, kicks=2)
    res = search_extreme(cps, _delay_skew, budget=120, seed=1)
    plain = [_delay_skew(simulate(cps, AdversarialPlant(Objective(timing=t), seed=1)))
             for t in (-1, 0, 1)]
    assert res.baseline == plain[1]
    assert res.value > max(plain)
    assert res.report is not None and res.report.ok
    assert res.history == sorted(res.history) and res.evaluations == 120
    # the recorded decisions replay the best run exactly
    again = simulate(cps, AdversarialPlant(Objective(overrides=res.overrides),
                                           seed=res.plant_seed))
    assert again.trace == res.execution.trace
    # minimising is the mirror image
    low = search_extreme(cps, _delay_skew, budget=120, seed=1, maximize=False)
    assert low.value < min(plain) and low.value < 0 < res.value


def test_search_over_signal_decisions_per_command() -> None:
    # distance in the first 12 s minus distance after: needs +ε on the first drive command and
    # −ε later, which a per-signal direction cannot express
    cps = robot_cps(targets=2)

    def objective(ex: Execution) -> F:
        v = ex.physics.lin_vel
        return v.integrate(F(0), F(12)) - v.integrate(F(12), F(40))

    res = search_extreme(cps, objective, budget=60, seed=3,
                         objective=Objective({"lin_vel": 1, "omega": 1}, timing=1))
    assert res.value > res.baseline and res.report.ok
    with pytest.raises(InputError, match="budget"):
        search_extreme(cps, objective, budget=0)


def test_simplest_between() -> None:
    assert simplest_between(F(1, 3), F(1, 2)) == F(1, 2)
    assert simplest_between(F(3, 10), F(4, 10)) == F(1, 3)
    assert simplest_between(F(-7, 3), F(-2, 1)) == -2
    assert simplest_between(F(-1, 7), F(1, 9)) == 0
    lo, hi = F(314159, 100000), F(314160, 100000)
    assert simplest_between(lo, hi) == F(355, 113)
    # no smaller denominator has a point in [lo, hi] (brute force)
    assert not any(lo <= F(-(-lo.numerator * q // lo.denominator), q) <= hi for q in range(1, 113))
    with pytest.raises(InputError):
        simplest_between(F(1), F(0))


def _slow_delivery(ex: Execution) -> bool:
    """Some A→B delivery took longer than 4/100 s."""
    return any(e.kind is EventKind.RECEIVE and e.cause.loc == "A"
               and e.time - ex.trace.get(e.cause).time > F(4, 100) for e in ex.trace.at("B"))


def test_shrink_a_seeded_failing_run_to_one_simple_choice() -> None:
    cps = ping_pong(limit=6, kicks=2)
    sched, ex = Schedule.of(cps, RandomPlant(seed=5))
    assert _slow_delivery(ex) and len(sched.entries) == 28
    assert sched.replay()[0].trace == ex.trace          # a schedule reproduces its run
    res = shrink(sched, _slow_delivery)
    assert res.final_key < res.initial_key
    # everything else reverts to the nominal plant; the one slow delay is the simplest > 4/100
    assert [(k, v) for k, v in res.value.entries] == [(("delivery", ("A", "B", 0)), F(1, 20))]
    assert res.execution is not None and _slow_delivery(res.execution)
    assert cps.check(res.execution).ok
    ex2, plant = res.value.replay()
    assert isinstance(plant, SchedulePlant) and _slow_delivery(ex2)


def test_shrink_external_schedule_to_fewest_events() -> None:
    # a kick arriving after t = 30 makes the run fail; shrink the operator's schedule
    def fails(sends: tuple[ExternalSend, ...]) -> bool:
        ex = simulate(ping_pong(sends=sends))
        return any(e.time > 30 for e in ex.trace.at("A"))

    sends = tuple(ExternalSend.at(F(1) + 7 * k + F(k, 13), mk_imm_mesg(PONG, 0))
                  for k in range(6))
    assert fails(sends)
    res = shrink(sends, fails)
    assert len(res.value) == 1
    (only,) = res.value
    assert only.window.lo == only.window.hi and only.window.lo.denominator == 1
    assert not fails((ExternalSend.at(only.window.lo - 1, mk_imm_mesg(PONG, 0)),))


def test_shrink_choice_sequences() -> None:
    r = shrink([F(7, 13), F(22, 7), F(-5, 3), F(100, 37), F(1, 9)], lambda s: sum(s) >= 3)
    assert r.value == [F(3)] and r.steps > 0
    # toward 1/2 (a choice sequence whose missing entries mean 1/2), sizes ranked first
    seq = (F(377, 1000), F(901, 1000), F(2, 3), F(7, 11))
    r = shrink(seq, lambda s: len(s) >= 2 and s[1] > F(3, 4) and s[0] < F(2, 5),
               toward=F(1, 2))
    assert r.value == (F(1, 3), F(1))
    with pytest.raises(InputError, match="does not fail"):
        shrink([F(1)], lambda s: False)
    with pytest.raises(InputError, match="cannot shrink"):
        shrink(3, lambda s: True)
