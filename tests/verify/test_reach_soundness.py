"""Soundness of the unicycle kernel on random schedules (independent of the iCreate): random and
adversarial admissible signals (the simulator's plants, exact rationals), integrated by
``roscert.physics`` with arb enclosures, never leave the proved boxes."""

from __future__ import annotations

import random
from fractions import Fraction as Q
from typing import Any

import pytest
from flint import arb

from roscert.agents import EnvelopePhase, QInterval
from roscert.physics import ICreate, PiecewisePolynomial
from roscert.sim import AdversarialPlant, Objective, RandomPlant
from roscert.verify import PoseBox, UnicycleSchedule, VelocityCommand, prove_reach


def _exact(x: arb) -> Q:
    m, e = x.mid().man_exp()
    mi, ei = int(m), int(e)
    return Q(mi << ei) if ei >= 0 else Q(mi, 1 << -ei)


def _inside(val: Any, iv: QInterval) -> bool:
    if isinstance(val, arb):
        return bool(_exact(val.lower()) >= iv.lo - Q(1, 10**12)
                    and _exact(val.upper()) <= iv.hi + Q(1, 10**12))
    return bool(iv.lo <= val <= iv.hi)


def _schedule(rng: random.Random) -> UnicycleSchedule:
    n = rng.randint(2, 4)
    t = Q(rng.randint(0, 20), 100)
    cmds = []
    for k in range(n):
        width = Q(rng.randint(0, 10), 100)
        last = k == n - 1
        v = Q(0) if last else Q(rng.randint(-10, 30), 100)
        w = Q(0) if last else Q(rng.randint(-100, 100), 100)
        ev = Q(0) if last else Q(rng.randint(0, 3), 100)
        ew = Q(0) if last else Q(rng.randint(0, 5), 100)
        cmds.append(VelocityCommand(QInterval(t, t + width), v, w, ev, ew))
        t = t + width + Q(rng.randint(5, 300), 100)
    return UnicycleSchedule(tuple(cmds), Q(rng.randint(0, 30), 100),
                            reference=(Q(rng.randint(-5, 5)), Q(rng.randint(1, 5))))


def _run(s: UnicycleSchedule, rng: random.Random, plant: Any) -> tuple[ICreate, list[Q]]:
    times: list[Q] = []
    for c in s.commands:
        lo = max(c.receive.lo, times[-1] + Q(1, 10**4)) if times else c.receive.lo
        times.append(lo + (c.receive.hi - lo) * Q(rng.randint(0, 8), 8))
    sig = {"lin_vel": PiecewisePolynomial.constant(0), "omega": PiecewisePolynomial.constant(0)}
    for k, (c, tk) in enumerate(zip(s.commands, times, strict=True)):
        for name, target, eps in (("lin_vel", c.linear, c.eps_linear),
                                  ("omega", c.angular, c.eps_angular)):
            before = sig[name](tk)
            reac = s.reaction_time if s.reaction_time > 0 else Q(1, 10**6)
            ph = EnvelopePhase(QInterval.point(tk), None, QInterval.point(before), target, eps,
                               reac)
            sig[name] = sig[name].restricted_after(tk, plant.actuate((k, name), name, ph, before))
    return ICreate.from_velocities(sig["lin_vel"], sig["omega"]), times


def _check(box: PoseBox, ic: ICreate, t: Q, ref: tuple[Q, Q]) -> None:
    x, y, th = ic.pose(t)
    assert _inside(x, box.x) and _inside(y, box.y) and _inside(th, box.theta), box.instant
    rx, ry = arb(ref[0].numerator) / ref[0].denominator, arb(ref[1].numerator) / ref[1].denominator
    n = (rx * rx + ry * ry).sqrt()
    assert box.xp is not None and box.yp is not None
    assert _inside((rx * x + ry * y) / n, box.xp) and _inside((rx * y - ry * x) / n, box.yp)


@pytest.mark.parametrize("seed", range(8))
def test_random_schedules_random_runs(seed: int) -> None:
    rng = random.Random(seed)
    s = _schedule(rng)
    if s.reaction_time == 0:
        s = UnicycleSchedule(s.commands, Q(1, 10**6), s.reference)
    last = len(s.commands) - 1
    proof = prove_reach(s, events={"last": last, "first": 0})
    boxes = proof.claim.boxes
    assert s.reference is not None
    plants: list[Any] = [RandomPlant(seed=seed * 10 + i) for i in range(3)]
    plants += [AdversarialPlant(Objective({"lin_vel": a, "omega": b}), seed=seed)
               for a in (1, -1) for b in (1, -1)]
    for plant in plants:
        ic, times = _run(s, rng, plant)
        _check(boxes["last"], ic, times[last], s.reference)
        _check(boxes["first"], ic, times[0], s.reference)
        _check(boxes["rest"], ic, times[last] + s.reaction_time, s.reference)
