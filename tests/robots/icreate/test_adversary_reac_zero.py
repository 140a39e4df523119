"""``adversarial_spread`` at ``mt3`` with ``reacTime = 0`` (soundness audit F6): the run then
ends at the last receive itself, which used to be skipped, leaving every ``mt3`` coordinate at
the origin (zero spread)."""

from __future__ import annotations

import dataclasses
from fractions import Fraction

from roscert.geometry import Cart2D
from roscert.robots.icreate import DEFAULT_PARAMS, adversarial_spread
from roscert.robots.icreate._schedule import schedule_for
from roscert.verify import prove_reach

Q = Fraction


def _f(q: Fraction) -> float:
    return q.numerator / q.denominator


def test_mt3_spread_with_zero_reaction_time() -> None:
    params = dataclasses.replace(DEFAULT_PARAMS, reac_time=Q(0))
    target = (Q(0), Q(-2))
    adv = adversarial_spread(target, params, step=0.05)
    _, sched = schedule_for(Cart2D(*target), params)
    box = prove_reach(sched, events={"mt3": len(sched.commands) - 1}).claim.boxes["mt3"]
    lo, hi = adv.extremes["mt3"]["y"]
    assert lo < -1.5 and hi - lo > 0  # the robot has driven ≈ 2 m south by mt3
    for coord, iv in box.coordinates().items():
        lo, hi = adv.extremes["mt3"][coord]
        # admissible runs stay in the proved box and reach most of it (tightness ≥ 0.5)
        assert _f(iv.lo) - 1e-9 <= lo and hi <= _f(iv.hi) + 1e-9, coord
        assert hi - lo >= 0.5 * _f(iv.width), (coord, hi - lo, _f(iv.width))
