"""roscert.verify region machinery: RegionBox partitions, the branch-and-bound driver, BoxField's
one-sided decisions, interval receive times, and the kernel's target-box error rule."""

from __future__ import annotations

import copy
import random
from collections.abc import Callable, Sequence
from fractions import Fraction as F
from typing import Any

import pytest
from flint import arb

from roscert.agents import QInterval
from roscert.errors import BranchUndecided, InputError, SpecError
from roscert.reals import BallField
from roscert.verify import (
    BoxField,
    Outcome,
    Proved,
    RegionBox,
    UnicycleSchedule,
    VelocityCommand,
    branch_and_bound,
    prove_reach,
    prove_target_error,
    receive_intervals,
)


def _area(box: RegionBox) -> F:
    return box.width(0) * box.width(1)


def test_split_is_an_exact_partition_with_the_cut_above() -> None:
    box = RegionBox(((F(-1), F(1)), (F(-2), F(3))))
    lower, upper = box.split(1, F(0))
    assert lower.bounds[1] == (F(-2), F(0)) and lower.hi_open == (False, True)
    assert upper.bounds[1] == (F(0), F(3)) and upper.hi_open == (False, False)
    # a closed top can be peeled off as its own face (the program's branch point y = 0)
    top_lower, face = RegionBox(((F(1), F(2)), (F(-1), F(0)))).split(1, F(0))
    assert face.bounds[1] == (F(0), F(0)) and top_lower.hi_open[1]
    a, b = box.bisect()          # widest axis (y) at its midpoint
    assert a.bounds[1] == (F(-2), F(1, 2)) and _area(a) + _area(b) == _area(box)
    with pytest.raises(InputError):
        lower.split(1, F(0))     # the open top is not part of the box
    with pytest.raises(InputError):
        box.split(0, F(5))


def _peak(box: RegionBox) -> Outcome[str]:
    """A toy prover: f(x, y) = −(x − 1/3)² − (y + 1/5)² on the box, bounded by interval
    arithmetic (loose by the box width); excluded where x < −3/4; branch at y = 0."""
    (xlo, xhi), (ylo, yhi) = box.bounds
    if xlo < F(-3, 4):
        return Outcome("excluded", reason="x < -3/4", refine=xhi > F(-3, 4))
    if ylo < 0 < yhi:
        return Outcome("split", reason="branch", split_at=(1, F(0)))

    def sq_hi(lo: F, hi: F, c: F) -> F:
        return F(0) if lo <= c <= hi else min((lo - c) ** 2, (hi - c) ** 2)
    return Outcome("proved", value=-(sq_hi(xlo, xhi, F(1, 3)) + sq_hi(ylo, yhi, F(-1, 5))),
                   payload=f"{box.bounds}")


def _reversed_map(fn: Callable[[Any], Any], items: Sequence[Any], *,
                  on_done: Callable[[int], None] | None = None) -> list[Any]:
    """A mapper that finishes the items in reverse order (like an out-of-order cluster)."""
    out: list[Any] = [None] * len(items)
    for i in reversed(range(len(items))):
        out[i] = fn(items[i])
        if on_done is not None:
            on_done(i)
    return out


def test_branch_and_bound_refines_splits_excludes_and_is_order_independent() -> None:
    region = [RegionBox(((F(-1), F(1)), (F(-1), F(1))))]
    ticks: list[tuple[int, int]] = []
    s = branch_and_bound(_peak, region, tolerance=F(1, 100), budget=500, batch=8,
                         min_width=F(1, 64), on_progress=lambda d, t: ticks.append((d, t)))
    t = branch_and_bound(_peak, region, tolerance=F(1, 100), budget=500, batch=8,
                         min_width=F(1, 64), run=_reversed_map)
    assert s == t
    assert s.status == "converged" and s.worst is not None and s.reference is not None
    worst = s.worst[1].value
    assert s.reference[1].value <= worst <= s.reference[1].value + F(1, 100)
    assert worst >= 0                   # the true maximum 0 at (1/3, −1/5) is covered
    assert sum(_area(b) for b, _ in s.leaves) == 4      # a partition of the region
    assert all(not (b.bounds[1][0] < 0 < b.bounds[1][1]) for b, _ in s.leaves)
    ex = s.of_kind("excluded")
    assert ex and all(b.bounds[0][0] < F(-3, 4) for b, _ in ex)
    assert all(b.max_width <= F(1, 64) for b, o in ex if o.refine)
    assert ticks[-1] == (s.evaluations, s.evaluations)


def test_budget_stops_the_search_and_says_so() -> None:
    s = branch_and_bound(_peak, [RegionBox(((F(-1), F(1)), (F(-1), F(1))))],
                         tolerance=F(1, 10**6), budget=12, batch=4)
    assert s.status == "budget" and s.evaluations <= 12
    with pytest.raises(InputError) as exc:
        branch_and_bound(_peak, [RegionBox(((F(0), F(1)),))] * 3, budget=2)
    assert exc.value.field == "budget"


def test_boxfield_decides_one_sided_inputs() -> None:
    f = BoxField(96)
    y_below = f.input(F(-1), F(0), hi_open=True)
    x_neg = f.input(F(-3), F(-2))
    assert f.is_negative(y_below) and f.sign(y_below) == -1
    a = f.atan2(y_below, x_neg)            # polarTheta on y < 0, x < 0: in [−π, −π/2)
    assert a.is_finite() and a.upper() < -arb.pi() / 2 and a.contains(-arb.pi())
    g = BoxField(96)
    y_above = g.input(F(0), F(1, 3))       # [0, 1/3]: the negative x-axis maps to π
    x2 = g.input(F(-3), F(-2))
    assert not g.is_negative(y_above)
    b = g.atan2(y_above, x2)
    assert b.contains(arb.pi()) and b.lower() > arb.pi() / 2
    plain = BallField(96)
    with pytest.raises(BranchUndecided):
        plain.atan2(y_below, x_neg)
    with pytest.raises(BranchUndecided):   # derived values are ordinary closed balls
        f.is_negative(f.mul(y_below, f.const(1)))
    # every point of the box lies in the ball: sample exact points against the polar angle
    for yq in (F(-1), F(-1, 2), F(-1, 10**9)):
        for xq in (F(-3), F(-5, 2), F(-2)):
            assert a.overlaps(arb.atan2(arb(yq.numerator) / yq.denominator,
                                        arb(xq.numerator) / xq.denominator))


def test_receive_intervals_of_interval_delays_are_the_hull() -> None:
    args = (F(1, 1000), F(1, 100), F(0), F(1, 100))
    delays: list[F | QInterval] = [F(0), QInterval(F(1), F(3, 2)), F(1), QInterval(F(10), F(11))]
    hull = receive_intervals(delays, *args)
    rng = random.Random(4)
    for _ in range(20):
        point = [F(0), F(1) + F(rng.randrange(501), 1000), F(1), F(10) + F(rng.randrange(101), 100)]
        for h, iv in zip(hull, receive_intervals(point, *args), strict=True):
            assert h.lo <= iv.lo and iv.hi <= h.hi
    lo = receive_intervals([F(0), F(1), F(1), F(10)], *args)
    hi = receive_intervals([F(0), F(3, 2), F(1), F(11)], *args)
    assert [(h.lo, h.hi) for h in hull] == [(a.lo, b.hi) for a, b in zip(lo, hi, strict=True)]


def _schedule(d1: QInterval, d3: QInterval, ref: tuple[F, F]) -> UnicycleSchedule:
    ivs = receive_intervals([F(0), d1, F(1), d3], F(1, 1000), F(1, 100), F(0), F(1, 100))
    cmds = [(F(0), F(1, 2), F(0), F(1, 100)), (F(0), F(0), F(0), F(0)),
            (F(1, 10), F(0), F(1, 500), F(1, 650)), (F(0), F(0), F(0), F(0))]
    return UnicycleSchedule(tuple(VelocityCommand(iv, *c) for iv, c in zip(ivs, cmds,
                                                                            strict=True)),
                            F(1, 10), reference=ref)


def test_target_error_bounds_every_target_of_the_box() -> None:
    # targets near (1, 1): turn ≈ π/4 / (1/2) s, drive ≈ √2 / (1/10) s
    tx, ty = QInterval(F(19, 20), F(21, 20)), QInterval(F(19, 20), F(21, 20))
    reach = prove_reach(_schedule(QInterval(F(1470, 1000), F(1670, 1000)),
                                  QInterval(F(1343, 100), F(1485, 100)), (F(1), F(1))),
                        events={}, rest=True, tolerance=F(1, 100))
    err = prove_target_error(reach, tx, ty)
    c = err.claim
    rest = reach.claim.boxes["rest"]
    assert isinstance(err, Proved) and err.label == "unknown"
    assert -c.distance <= c.xp_err.lo and c.yp_err.hi <= c.distance
    # sample poses the reach boxes allow (world box and reference-frame box) and targets of the
    # box: every pair obeys the three bounds (floats with a 1e-9 m margin: a test, not a proof)
    rng = random.Random(7)
    u = (1 / 2 ** 0.5, 1 / 2 ** 0.5)
    hits = 0
    for _ in range(4000):
        px = rng.uniform(float(rest.x.lo), float(rest.x.hi))
        py = rng.uniform(float(rest.y.lo), float(rest.y.hi))
        a, b = px * u[0] + py * u[1], u[0] * py - u[1] * px
        assert rest.xp is not None and rest.yp is not None
        if not (float(rest.xp.lo) <= a <= float(rest.xp.hi)
                and float(rest.yp.lo) <= b <= float(rest.yp.hi)):
            continue
        hits += 1
        qx = rng.uniform(float(tx.lo), float(tx.hi))
        qy = rng.uniform(float(ty.lo), float(ty.hi))
        r = (qx * qx + qy * qy) ** 0.5
        ex = (px * qx + py * qy) / r - r
        ey = (qx * py - qy * px) / r
        assert ((px - qx) ** 2 + (py - qy) ** 2) ** 0.5 <= float(c.distance) + 1e-9
        assert float(c.xp_err.lo) - 1e-9 <= ex <= float(c.xp_err.hi) + 1e-9
        assert float(c.yp_err.lo) - 1e-9 <= ey <= float(c.yp_err.hi) + 1e-9
    assert hits > 500
    # the point case is tighter than the box
    point = prove_target_error(reach, QInterval.point(1), QInterval.point(1))
    assert point.claim.distance < c.distance
    # the transport path (what Dask uses) rebuilds the kernel result
    again = copy.deepcopy(err)
    assert isinstance(again, Proved) and again.claim == err.claim
    with pytest.raises(SpecError):
        prove_target_error(reach, QInterval(F(-1), F(1)), QInterval(F(-1), F(1)))
    with pytest.raises(SpecError):
        prove_target_error(reach, tx, ty, "mt3")
