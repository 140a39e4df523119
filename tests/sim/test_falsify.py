"""roscert.sim.falsify: seeds from the proof, infeasible runs as an outcome, checked results."""

from __future__ import annotations

from fractions import Fraction as Q

import pytest

from roscert.errors import InputError
from roscert.robots.train import TrainParams, TrainRun, run_horizon, train_cps
from roscert.robots.train._runs import proof_seeds
from roscert.sim import Objective, Seed, corner_seeds, falsify, resolution_for


def _train(p: TrainParams):
    h = run_horizon(p, 1)
    return train_cps(p, horizon=h), h


def test_every_run_infeasible_is_reported_not_raised():
    p = TrainParams(controller_timing="legacy", proc_time=Q(1, 100))
    cps, h = _train(p)
    res = falsify(cps, lambda ex: Q(0), [Seed("late", Objective(timing=1))], budget=5,
                  horizon=h)
    assert not res.found and res.worst is None and res.evaluations == res.infeasible == 5
    assert res.outcome().startswith("every one of 5 adversarial runs was infeasible")
    assert "procTime" in res.notes[0]


def test_the_proofs_corner_refutes_just_past_the_threshold():
    p = TrainParams(controller_timing="legacy", max_delay=Q(1251, 100))   # sup 98.01
    cps, h = _train(p)
    seeds = proof_seeds(p, "wall")
    assert seeds[0].resolution > 1000   # the grid is refined to the proof's margin (0.01 m)

    def margin(ex):
        return TrainRun.of(p, ex, h, "x").clearance - Q(1, 10**9)

    res = falsify(cps, margin, seeds, budget=4, horizon=h)
    assert res.found and res.execution is not None and cps.check(res.execution).ok
    assert res.evaluations == 1 and res.seed is seeds[0]
    # the default grid (one step of 1/1000 inside each open end) does not reach the wall
    coarse = falsify(cps, margin, [Seed("coarse", seeds[0].objective)], budget=1, horizon=h)
    assert not coarse.found and coarse.worst_value > 0


def test_seed_helpers():
    assert resolution_for(Q(10), Q(1, 100)) == 4000 and resolution_for(Q(1), Q(0)) == 1000
    from roscert.robots.pair import pair_system

    seeds = corner_seeds(pair_system().cps)
    assert len(seeds) == 48   # timing late/early/random x 2^4 band edges
    assert seeds[0].objective.timing == 1 and set(seeds[0].objective.signals) == {
        "lin_vel_a", "omega_a", "lin_vel_b", "omega_b"}
    with pytest.raises(InputError, match="budget"):
        falsify(pair_system().cps, lambda ex: 0, seeds, budget=0)
