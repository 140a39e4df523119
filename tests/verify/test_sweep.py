"""Kernel: swept tubes over all time, placements, separation bounds."""

from __future__ import annotations

from fractions import Fraction as Q

import pytest

from roscert.errors import SpecError
from roscert.geometry import Cart2D
from roscert.robots.icreate import DEFAULT_PARAMS, MOVABLEBASE, icreate_cps
from roscert.sim import make_plant, simulate
from roscert.verify import (
    Placement,
    cps_schedules,
    prove_reach,
    prove_sweep,
    separation_bound,
)


def _tube(target: Cart2D[Q]):  # type: ignore[no-untyped-def]
    cps = icreate_cps(target, DEFAULT_PARAMS)
    s = cps_schedules(cps, [MOVABLEBASE])[MOVABLEBASE]
    rest = s.commands[-1].receive.hi + s.reaction_time
    samples = [Q(k, 2) for k in range(1, int(rest * 2) + 1)]
    return cps, prove_sweep(prove_reach(s, samples=samples))


def test_swept_tube_contains_simulated_runs_at_every_sampled_time() -> None:
    cps, tube = _tube(Cart2D(Q(1), Q(1, 2)))
    pieces = tube.claim.pieces
    assert pieces[-1].forever and pieces[0].time.lo == 0
    for a, b in zip(pieces, pieces[1:], strict=False):
        assert a.time.hi == b.time.lo            # consecutive: every instant is covered
    for plant, seed in (("adversarial", 0), ("adversarial", 1), ("random", 2)):
        ex = simulate(cps, make_plant(plant, seed=seed))
        for k in range(0, 30 * 16):
            t = Q(k, 16)
            x, y = ex.physics.position.enclose(t)
            assert any(p.covers(t) and x.overlaps(_iv(p.x)) and y.overlaps(_iv(p.y))
                       for p in pieces), (plant, t)


def _iv(iv):  # type: ignore[no-untyped-def]
    from flint import arb, fmpq

    lo, hi = fmpq(iv.lo.numerator, iv.lo.denominator), fmpq(iv.hi.numerator, iv.hi.denominator)
    return arb(lo).union(arb(hi))


def test_sweep_needs_a_rest_box() -> None:
    cps = icreate_cps(Cart2D(Q(1), Q(0)), DEFAULT_PARAMS)
    s = cps_schedules(cps, [MOVABLEBASE])[MOVABLEBASE]
    with pytest.raises(SpecError, match="rest"):
        prove_sweep(prove_reach(s, events={"c0": 0}, rest=False))


def test_placement_is_exact_and_checked() -> None:
    with pytest.raises(SpecError, match="unit"):
        Placement(Q(0), Q(0), Q(1), Q(1))
    p = Placement(Q(1), Q(2), Q(3, 5), Q(4, 5))
    from roscert.agents import QInterval

    bx, by = p.box(QInterval(Q(1), Q(1)), QInterval(Q(0), Q(0)))
    assert (bx.lo, by.lo) == (Q(1) + Q(3, 5), Q(2) + Q(4, 5))


def test_separation_of_a_robot_with_itself_is_zero_and_far_apart_is_positive() -> None:
    _, tube = _tube(Cart2D(Q(1), Q(0)))
    here = Placement()
    assert separation_bound(tube, here, tube, here).claim.min_sq == 0
    far = Placement(Q(10), Q(0))
    sep = separation_bound(tube, here, tube, far).claim
    # robot A stays within x <= ~1.2, the copy 10 m east: at least ~8 m apart
    assert sep.min_sq > 64 and sep.pairs >= len(tube.claim.pieces)
