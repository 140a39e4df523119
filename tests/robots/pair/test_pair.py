"""The two-robot CPS: proved separation with a witness, the mutant refuted by a checked, shrunk
counterexample, and the proof's bound attacked by random and adversarial runs."""

from __future__ import annotations

import json
from fractions import Fraction as Q

import pytest

from roscert.certify import CertifiableSystem, SystemCertificate
from roscert.cli import main
from roscert.robots.icreate import DEFAULT_PARAMS, hw_agent
from roscert.robots.pair import (
    BASE_A,
    BASE_B,
    RADIUS,
    certified_wait,
    mutant_system,
    pair_cps,
    pair_system,
)
from roscert.sim import make_plant, simulate
from roscert.verify import KeepApartBound, Proved, Separation


@pytest.fixture(scope="module")
def proved() -> tuple[CertifiableSystem, SystemCertificate]:
    s = pair_system()
    return s, s.certify()


def test_pair_is_proved_with_a_checked_witness(proved: tuple[CertifiableSystem,
                                                              SystemCertificate]) -> None:
    _, cert = proved
    assert cert.label == "proved"
    assert cert.proof is not None and cert.proof.holds and cert.proof.margin > 0
    assert isinstance(cert.proof.basis.claim, Separation)
    assert isinstance(cert.attached, Proved) and isinstance(cert.attached.claim, KeepApartBound)
    assert cert.attached.claim.separation == cert.proof.basis.claim
    assert cert.witness is not None and cert.witness.ok
    assert set(cert.schedules) == {BASE_A, BASE_B}
    # B's first command arrives after A's last stop is obeyed (the coordinator's certified wait)
    a, b = cert.schedules[BASE_A], cert.schedules[BASE_B]
    assert b.commands[0].receive.lo >= a.commands[-1].receive.hi + a.reaction_time


def test_pair_reuses_the_single_robot_specs() -> None:
    cps = pair_cps()
    spec = cps.agents[BASE_A].spec  # type: ignore[union-attr]
    hw = hw_agent(DEFAULT_PARAMS)
    assert spec.reac_time == hw.reac_time and spec.motor_prec == hw.motor_prec
    assert cps.network.min_gap == DEFAULT_PARAMS.min_gap


def test_proved_bound_holds_on_random_and_adversarial_runs(
        proved: tuple[CertifiableSystem, SystemCertificate]) -> None:
    s, cert = proved
    assert cert.proof is not None
    sep = cert.proof.basis.claim
    robots = {r.loc: r for r in s.robots}
    for plant, seed in (("random", 1), ("random", 2), ("adversarial", 3), ("adversarial", 4)):
        ex = simulate(s.cps, make_plant(plant, seed=seed))
        assert s.cps.check(ex).ok
        for k in range(0, 40 * 8):
            t = Q(k, 8)
            ax, ay = robots[BASE_A].world_enclose(ex.physics, t)
            bx, by = robots[BASE_B].world_enclose(ex.physics, t)
            d2 = (ax - bx) ** 2 + (ay - by) ** 2
            # the run's squared distance can never be certainly below the proved minimum
            assert not d2 < float(sep.min_sq) * (1 - 1e-12), (plant, seed, t)


def test_mutant_is_refuted_by_a_checked_shrunk_counterexample() -> None:
    s = mutant_system()
    cert = s.certify()
    assert cert.label == "refuted"
    assert cert.proof is not None and not cert.proof.holds
    ex = cert.counterexample
    assert ex is not None and s.cps.check(ex).ok
    assert cert.counterexample_margin is not None and cert.counterexample_margin[1] < 0
    # the bodies overlap: centre distance below 2 radii at the reported instant
    assert cert.counterexample_at is not None
    robots = {r.loc: r for r in s.robots}
    lo, hi = s.property.margin_at(ex, robots, cert.counterexample_at)
    assert hi < 0 and lo <= hi
    data = cert.to_json()
    assert data["counterexample"]["label"] == "checked"
    assert data["counterexample"]["events"] == len(ex.trace)


def test_a_too_short_wait_is_not_proved() -> None:
    cert = pair_system(wait=certified_wait() / 3).certify()
    assert cert.label in ("refuted", "unknown")
    assert cert.proof is not None and not cert.proof.holds


def test_cli_certify_pair_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["certify", "pair", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["label"] == "proved" and data["witness"]["label"] == "checked"
    assert Q(data["proof"]["min_centre_distance_m_at_least"]) > 2 * RADIUS


def test_cli_certify_pair_mutant_pictures(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["certify", "pair", "--mutant", "--out", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "REFUTED" in out
    files = sorted(p.suffix for p in tmp_path.iterdir())
    assert files == [".png", ".svg"]
    assert (next(tmp_path.glob("*.svg")).read_text()).startswith("<svg")


def test_cli_simulate_pair(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "pair", "--runs", "2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["violations"] == 0 and all(r["checked"] for r in data["runs"])
    assert main(["simulate", "pair", "--runs", "1", "--plant", "nominal", "--mutant"]) == 1
