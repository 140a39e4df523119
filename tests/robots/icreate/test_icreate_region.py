"""certify_region: one proved bound for every target of a rectangle (design §3a last bullet)."""

from __future__ import annotations

import json
from fractions import Fraction as F

import pytest
from flint import fmpq

from roscert.errors import InputError
from roscert.geometry import Cart2D
from roscert.robots.icreate import DEFAULT_PARAMS, certify_target, icreate_cps, robot_pure_program
from roscert.robots.icreate._region import ICreateRegionCertificate, certify_region, prove_box
from roscert.sim import simulate
from roscert.verify import RegionBox

P = DEFAULT_PARAMS


@pytest.fixture(scope="module")
def region() -> ICreateRegionCertificate:
    # straddles y = 0 on the negative x-axis side too: both sign branches and the π cut
    return certify_region(F(-3, 2), F(-1), F(-1, 4), F(1, 2), P, splits=2, tolerance=F(1, 20))


def _leaf_of(cert: ICreateRegionCertificate, x: F, y: F) -> RegionBox:
    for box, _ in cert.proofs:
        (xlo, xhi), (ylo, yhi) = box.bounds
        if (xlo <= x <= xhi and (x < xhi or not box.hi_open[0])
                and ylo <= y <= yhi and (y < yhi or not box.hi_open[1])):
            return box
    raise AssertionError(f"no proved leaf holds ({x}, {y})")


def test_region_is_proved_and_partitioned(region: ICreateRegionCertificate) -> None:
    c = region
    assert c.label == "proved" and c.status == "converged" and not c.failures
    assert c.reference is not None and c.distance is not None
    assert c.reference[1] <= c.distance <= c.reference[1] + c.tolerance
    area = sum(b.width(0) * b.width(1) for b, _ in c.proofs)
    assert area == F(1, 2) * F(3, 4)
    # no proved leaf straddles the branch y = 0
    assert all(not (b.bounds[1][0] < 0 < b.bounds[1][1]) for b, _ in c.proofs)
    assert any(b.bounds[1][1] == 0 and b.hi_open[1] for b, _ in c.proofs)


def test_a_box_straddling_y0_asks_to_split_there() -> None:
    o = prove_box(RegionBox(((F(2), F(3)), (F(-1, 2), F(1, 2)))), P, F(1, 10), F(1, 20))
    assert o.kind == "split" and o.split_at == (1, F(0))
    below = prove_box(RegionBox(((F(2), F(3)), (F(-1, 2), F(0))), (False, True)), P,
                      F(1, 10), F(1, 20))
    assert below.kind == "proved" and below.payload is not None
    assert below.payload.proof.claim.reach.schedule.commands[0].angular == -P.rotspeed


def test_sampled_targets_stay_within_the_region_bound(region: ICreateRegionCertificate) -> None:
    c = region
    assert c.distance is not None and c.xp_err is not None and c.yp_err is not None
    samples = [(F(-3, 2), F(-1, 4)), (F(-1), F(1, 2)), (F(-5, 4), F(0)), (F(-6, 5), F(-1, 10**6)),
               (F(-11, 10), F(1, 3))]
    for x, y in samples:
        leaf = _leaf_of(c, x, y)
        res = dict(c.proofs)[leaf]
        # the leaf's delay intervals hold the program's exact delays for this target
        exact = robot_pure_program(Cart2D(x, y), P)
        for iv, (d, _) in zip(res.delays, exact, strict=True):
            assert iv.lo <= d <= iv.hi
        leaf_cmds = res.proof.claim.reach.schedule.commands
        assert leaf_cmds[0].angular == exact[0][1].theta        # the same sign branch
        # the point certificate's rest box meets the disc the region proves
        point = certify_target((x, y), P, witness=False).final_box
        nx = min(max(x, point.x.lo), point.x.hi) - x
        ny = min(max(y, point.y.lo), point.y.hi) - y
        assert nx * nx + ny * ny <= c.distance ** 2
        # simulated executions (checked by CPS.check) end within the proved bounds
        cps = icreate_cps(Cart2D(x, y), P)
        for plant, seed in (("nominal", None), ("adversarial", 1), ("random", 2)):
            ex = simulate(cps, plant, seed=seed)
            assert not any(cps.check(ex).violations.values())
            recv = [e for e in ex.trace.at("MOVABLEBASE") if e.is_receive]
            px, py, _ = ex.physics.pose(recv[3].time + P.reac_time)
            dx = px - fmpq(x.numerator, x.denominator)
            dy = py - fmpq(y.numerator, y.denominator)
            dist2 = dx * dx + dy * dy
            for bound in (c.distance, res.proof.claim.distance):
                assert dist2 < fmpq(bound.numerator, bound.denominator) ** 2


def test_excluded_boxes_are_reported_not_dropped() -> None:
    c = certify_region(F(-1, 2), F(1, 2), F(0), F(1, 2), P, min_radius=F(1, 5), splits=2,
                       tolerance=F(1, 5), witness=False)
    assert c.label == "unknown" and not c.failures and c.excluded   # no witness
    r2 = F(1, 25)
    for box, reason in c.excluded:
        near = sum((F(0) if lo <= 0 <= hi else min(lo * lo, hi * hi)) for lo, hi in box.bounds)
        assert near < r2 and "nztp" in reason
    for box, _ in c.proofs:
        near = sum((F(0) if lo <= 0 <= hi else min(lo * lo, hi * hi)) for lo, hi in box.bounds)
        assert near >= r2
    area = sum(b.width(0) * b.width(1) for b, _ in [*c.proofs, *c.excluded])
    assert area == F(1, 2)
    assert F(1, 5) <= c.excluded_radius() <= F(2, 5)
    data = c.to_json(leaves=False)
    assert data["excluded"]["count"] == len(c.excluded) and data["label"] == "unknown"


def test_json_is_exact_and_outward(region: ICreateRegionCertificate) -> None:
    data = json.loads(json.dumps(region.to_json()))
    assert data["schema"] == "roscert.icreate-region-certificate/1"
    assert data["label"] == "proved" and data["witness"]["ok"]
    exact = F(data["distance_m"]["exact"])
    assert exact == region.distance
    assert F(data["distance_m"]["upper"]) >= exact
    lo, hi = (F(v) for v in data["yp_err"]["decimal"])
    assert region.yp_err is not None
    assert lo <= region.yp_err.lo and region.yp_err.hi <= hi
    assert len(data["leaves"]) == len(region.proofs)
    assert max(F(leaf["distance"]) for leaf in data["leaves"]) == exact


@pytest.mark.parametrize("kwargs, field", [
    ({"min_radius": F(0)}, "min_radius"), ({"tolerance": F(-1)}, "tolerance"),
    ({"splits": 0}, "splits"),
    # more initial sub-boxes than the budget: refused before the grid is built (10^12 here)
    ({"splits": 10**6, "budget": 10**6}, "budget"), ({"budget": True}, "budget")])
def test_bad_input_names_the_field(kwargs: dict[str, F], field: str) -> None:
    with pytest.raises(InputError) as exc:
        certify_region(1, 2, 1, 2, P, **kwargs)  # type: ignore[arg-type]
    assert exc.value.field == field
    with pytest.raises(InputError) as exc:
        certify_region(2, 1, 1, 2, P)
    assert exc.value.field == "region.x"


def test_same_result_on_two_dask_workers() -> None:
    args = (F(1), F(2), F(-1, 2), F(1, 2))
    one = certify_region(*args, P, splits=2, tolerance=F(1, 10), witness=False)
    two = certify_region(*args, P, splits=2, tolerance=F(1, 10), witness=False, workers=2)
    a, b = one.to_json(), two.to_json()
    a.pop("seconds")
    b.pop("seconds")
    assert a == b and one.distance == two.distance
