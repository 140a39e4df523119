"""Campaigns against certificates: no admissible run leaves a proved box (exact simulator runs
strictly, float campaigns within their documented tolerance), escapes are detected, tightness,
the certificate page."""

from __future__ import annotations

import dataclasses
from fractions import Fraction as Q
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from roscert.agents import QInterval
from roscert.errors import InputError
from roscert.robots.icreate import (
    ADVERSARIAL_CORNERS,
    DEFAULT_PARAMS,
    FLOAT_ULPS_PER_STEP,
    ICreateCertificate,
    certify_target,
    exact_runs,
    float_tolerance,
    run_campaign,
    write_certificate_report,
)

_CACHE: dict[Any, ICreateCertificate] = {}


def cert(target: Any) -> ICreateCertificate:
    if target not in _CACHE:
        _CACHE[target] = certify_target(target)
    return _CACHE[target]


@pytest.mark.parametrize("target", [(1, 1), (-1, -1), (Q(1, 10), -2)])
def test_exact_runs_stay_strictly_inside(target: Any) -> None:
    """Seeded exact campaigns with all three plants: every run passes CPS.check and its exact pose
    enclosure lies in the proved boxes at mt3 and at rest, with no tolerance."""
    c = cert(target)
    boxes = {"rest": c.final_box.coordinates(), "mt3": c.mt3_box.coordinates()}
    for plant, n in (("nominal", 1), ("random", 3), ("adversarial", len(ADVERSARIAL_CORNERS))):
        camp = run_campaign(c, plant, n, seed=0, engine="exact")
        assert camp.ok and camp.label == "tested", (plant, camp)
        assert camp.escapes == camp.undecided == camp.spec_failures == 0
        assert all(v == 0 for e in camp.excess.values() for v in e.values())
    # the same check, made here from the runs themselves
    for r in exact_runs(c.target, DEFAULT_PARAMS, "adversarial", False, range(4)):
        assert r.ok, r.violations
        for inst, coords in r.poses.items():
            for k, (lo, hi) in coords.items():
                assert lo <= hi and boxes[inst][k].lo <= lo and hi <= boxes[inst][k].hi


def test_adversarial_seeds_cover_every_corner() -> None:
    assert len(set(ADVERSARIAL_CORNERS)) == 12
    c = cert((1, 1))
    adv = run_campaign(c, "adversarial", 12, engine="exact")
    rnd = run_campaign(c, "random", 12, engine="exact")
    # bang-bang corners spread wider than uniform random choices, in every coordinate
    for k in ("x", "y", "theta", "yp"):
        a, r = adv.extremes["rest"][k], rnd.extremes["rest"][k]
        assert a[1] - a[0] > r[1] - r[0], k
    nominal = run_campaign(c, "nominal", 2, engine="exact")
    assert all(t is None for t in nominal.tightness(c).values())   # identical runs: no spread


@pytest.mark.parametrize("target", [(1, 1), (-1, 1), (3, 4), (0, -5)])
def test_float_campaigns_within_tolerance(target: Any) -> None:
    c = cert(target)
    for plant in ("nominal", "random", "adversarial"):
        camp = run_campaign(c, plant, 3000, seed=7)
        assert camp.ok and camp.escapes == 0, (plant, camp.excess)
        assert camp.float_steps > 0
        for inst, ext in camp.excess.items():
            box = (c.final_box if inst == "rest" else c.mt3_box).coordinates()
            for k, beyond in ext.items():
                face = max(abs(float(box[k].lo)), abs(float(box[k].hi)))
                assert beyond <= camp.tolerance(face, directed=bool(camp.directed_runs))


def test_the_float_tolerance_is_needed_and_small() -> None:
    """The directed float adversary reaches the heading faces and steps a few ulps per float step
    past them (this is why float campaigns get a tolerance); exact runs never do."""
    c = cert((-1, 1))
    camp = run_campaign(c, "adversarial", 100, seed=0)
    beyond = camp.excess["rest"]["theta"]
    face = float(c.final_box.theta.hi)
    assert 0 < beyond <= camp.tolerance(face, directed=True)
    assert camp.tolerance(face, directed=True) < 1e-11             # still far below a nanometre
    assert float_tolerance(1.0, 10) == FLOAT_ULPS_PER_STEP * 10 * float(np.spacing(1.0))
    assert camp.tightness(c)["theta"] == pytest.approx(1.0, abs=1e-9)
    assert all(t is not None and 1 - 1e-9 <= t <= 1.01 for t in camp.tightness(c).values())


def _shrunk(c: ICreateCertificate) -> ICreateCertificate:
    """A certificate whose rest box is the middle third of the real one (a wrong claim)."""
    def third(iv: QInterval) -> QInterval:
        w = (iv.hi - iv.lo) / 3
        return QInterval(iv.lo + w, iv.hi - w)

    b = c.final_box
    small = dataclasses.replace(b, x=third(b.x), y=third(b.y), theta=third(b.theta))
    return dataclasses.replace(c, final_box=small)


def test_escapes_are_detected() -> None:
    bad = _shrunk(cert((1, 1)))
    exact = run_campaign(bad, "adversarial", 12, engine="exact")
    assert exact.escapes > 0 and exact.label == "refuted" and not exact.ok
    assert exact.excess["rest"]["theta"] > 0
    floats = run_campaign(bad, "adversarial", 500, seed=1)
    assert floats.escapes > 0 and floats.label == "refuted"
    assert floats.to_json(bad)["escapes"] == floats.escapes


def test_bad_arguments() -> None:
    c = cert((1, 1))
    for kwargs, field in (({"plant": "lucky"}, "plant"), ({"engine": "gpu"}, "engine"),
                          ({"runs": 0}, "runs"), ({"seed": -1}, "seed"),
                          ({"engine": "exact", "directed": True}, "directed"),
                          ({"plant": "random", "directed": True}, "directed")):
        with pytest.raises(InputError) as exc:
            run_campaign(c, **{"plant": "adversarial", "runs": 2, **kwargs})
        assert exc.value.field == field


def test_report_page(tmp_path: Path) -> None:
    c = cert((1, 1))
    exact = run_campaign(c, "adversarial", 3, engine="exact", keep=3)
    assert len(exact.executions) == 3
    floats = run_campaign(c, "adversarial", 200, seed=2)
    page = write_certificate_report(tmp_path / "r", c, campaigns=(floats, exact),
                                    runs=[("adversarial", e) for e in exact.executions])
    html = page.read_text()
    assert page.name == "index.html" and (tmp_path / "r" / "certificate.json").exists()
    assert "data:image/png;base64," in html and "<svg" in html
    assert "tested" in html and "adversarial (bang-bang corners + directed search)" in html
    with pytest.raises(InputError):
        write_certificate_report(tmp_path / "s", c, runs=[("lucky", exact.executions[0])])
