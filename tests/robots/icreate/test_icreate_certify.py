"""Certificates for single targets: label, JSON, soundness against admissible runs, tightness
against the adversary, comparison with the paper's box (spec §2.5, findings.md)."""

from __future__ import annotations

import hashlib
import json
from fractions import Fraction as Q
from pathlib import Path
from typing import Any

import pytest
from flint import arb

import roscert.robots.icreate as icreate_pkg
from roscert.agents import EnvelopePhase, QInterval
from roscert.errors import InputError, VerificationError
from roscert.physics import PiecewisePolynomial
from roscert.robots.icreate import (
    DEFAULT_PARAMS,
    MOVABLEBASE,
    ICreateCertificate,
    adversarial_spread,
    certify_target,
    hw_agent,
    icreate_cps,
    program_sha256,
)
from roscert.sim import AdversarialPlant, NominalPlant, Objective, RandomPlant, simulate
from roscert.verify import PoseBox, Witness, checked_witness

TARGETS = [(1, 1), (-1, 1), (-1, -1), (3, 4), (Q(1, 10), -2)]
_CACHE: dict[Any, ICreateCertificate] = {}


def cert(target: Any) -> ICreateCertificate:
    if target not in _CACHE:
        _CACHE[target] = certify_target(target)
    return _CACHE[target]


def _f(q: Q) -> float:
    return float(q)


def test_certificate_is_proved_with_a_checked_witness() -> None:
    c = cert((1, 1))
    assert c.label == "proved"
    assert c.witness is not None and c.witness.ok
    assert set(c.witness.checks) >= {"eventAxioms", "network", "agent:MOVABLEBASE",
                                     "agent:SWNODE", "agent:EXTERNALCMD", "physics", "exercises"}
    assert [d for d, _ in c.commands] == [Q(0), Q(1571, 1000), Q(1), Q(7071, 500)]
    assert c.final_box.instant == "rest" and c.mt3_box.instant == "mt3"
    assert c.mt3_box.time == c.receive_times[3]
    assert c.final_box.time.hi == c.receive_times[3].hi + DEFAULT_PARAMS.reac_time
    assert c.seconds < 5


def _nominal() -> tuple[Any, Any]:
    from roscert.geometry import Cart2D
    from roscert.robots.icreate import icreate_cps
    from roscert.sim import simulate

    cps = icreate_cps(Cart2D(Q(1), Q(1)), DEFAULT_PARAMS)
    return cps, simulate(cps, "nominal")


def test_without_a_witness_the_result_is_unknown_not_vacuous() -> None:
    # issue 12: vacuous only with a proof that the specs admit no run; a missing or failing
    # witness proves no conflict
    bare = certify_target((1, 1), witness=False)
    assert bare.label == "unknown"
    # no caller-supplied witness: the pipeline runs its own or none
    with pytest.raises(InputError, match="witness"):
        certify_target((1, 1), witness=lambda t, p: None)  # type: ignore[arg-type]
    cps, ex = _nominal()
    failing = checked_witness(cps, ex, "broken run",
                              extra={"delivery": ("a delivery took too long",)})
    assert not failing.ok and bare.proof.with_witness(failing).label == "unknown"


def test_a_hand_made_witness_is_refused() -> None:
    """Issue 11: ``Witness("made up", {"nothing": ()}).ok`` made a vacuous proof "proved"."""
    with pytest.raises(VerificationError, match="checked_witness"):
        Witness("made up", {"nothing": ()})
    forged = object.__new__(Witness)
    for name, value in (("_source", "made up"), ("_checks", {"nothing": ()}),
                        ("_poses", {}), ("_execution", None)):
        object.__setattr__(forged, name, value)
    assert not forged.ok
    bare = certify_target((1, 1), witness=False)
    with pytest.raises(VerificationError, match="checked_witness"):
        bare.proof.with_witness(forged)


def test_a_witness_outside_the_box_is_an_alarm() -> None:
    cps, ex = _nominal()
    far = checked_witness(cps, ex, "bogus", poses={"rest": (arb(5), arb(5), arb(0))})
    assert far.ok
    with pytest.raises(VerificationError, match="contradicts"):
        certify_target((1, 1), witness=False).proof.with_witness(far)


def test_json_exact_and_outward() -> None:
    c = cert((-1, 1))
    js = json.loads(json.dumps(c.to_json()))
    assert js["label"] == "proved" and js["target"] == ["-1", "1"]
    assert js["commands"][1]["delay"] == "589/125"
    assert js["program_sha256"] == program_sha256()
    src = Path(icreate_pkg.__file__).with_name("_program.py").read_bytes()
    assert program_sha256() == hashlib.sha256(src).hexdigest()
    for key, box in (("final_box", c.final_box), ("mt3_box", c.mt3_box)):
        for coord, iv in box.coordinates().items():
            lo, hi = js[key][coord]
            assert Q(lo) <= iv.lo and iv.hi <= Q(hi)               # printed decimals outward
            assert Q(hi) - Q(lo) - iv.width < Q(3, 10**9)
            assert [Q(v) for v in js[key]["exact"][coord]] == [iv.lo, iv.hi]
    assert js["paper_box"]["label"].startswith("paper")
    assert [Q(v) for v in js["receive_times"]["intervals"][0]] == [c.receive_times[0].lo,
                                                                 c.receive_times[0].hi]


@pytest.mark.parametrize("target", TARGETS)
def test_at_mt3_never_wider_than_the_paper(target: Any) -> None:
    c = cert(target)
    ours, paper = c.mt3_box.coordinates(), c.paper_box.coordinates()
    for coord in ("x", "y", "theta", "xp", "yp", "phi"):
        assert ours[coord].width <= paper[coord].width, coord


def _exact(x: Any) -> Q:
    m, e = x.mid().man_exp()
    mi, ei = int(m), int(e)
    return Q(mi << ei) if ei >= 0 else Q(mi, 1 << -ei)


def _inside(val: Any, iv: QInterval) -> bool:
    """The exact value (a rational, or an arb ball enclosing it) lies in the box, up to 1e-12
    for balls whose radius straddles a face."""
    if not isinstance(val, arb):
        return bool(iv.lo <= val <= iv.hi)
    slack = Q(1, 10**12)
    return bool(_exact(val.lower()) >= iv.lo - slack and _exact(val.upper()) <= iv.hi + slack)


def _poses_inside(c: ICreateCertificate, ex: Any) -> None:
    recvs = [e for e in ex.trace.at(MOVABLEBASE) if e.is_receive]
    assert len(recvs) == 4
    ux, uy = (arb(_f(v)) for v in (c.target.x, c.target.y))
    n = (ux * ux + uy * uy).sqrt()
    alpha = arb.atan2(uy, ux)
    for box, t in ((c.mt3_box, recvs[3].time),
                   (c.final_box, recvs[3].time + DEFAULT_PARAMS.reac_time)):
        x, y, th = ex.physics.pose(t)
        assert _inside(x, box.x) and _inside(y, box.y) and _inside(th, box.theta), box.instant
        xp, yp = (ux * x + uy * y) / n, (ux * y - uy * x) / n
        assert _inside(xp, box.xp) and _inside(yp, box.yp), box.instant
        assert box.phi is not None
        phi = (arb(th.numerator) / th.denominator if not isinstance(th, arb) else th) - alpha
        assert _inside(phi, box.phi)


@pytest.mark.parametrize("target", [(-1, 1), (Q(1, 10), -2)])
def test_sound_against_simulated_admissible_runs(target: Any) -> None:
    c = cert(target)
    cps = icreate_cps(c.target, DEFAULT_PARAMS)
    plants: list[Any] = [NominalPlant()] + [RandomPlant(seed=s) for s in range(4)]
    for i, sig in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)]):
        plants.append(AdversarialPlant(Objective({"lin_vel": sig[0], "omega": sig[1]},
                                                 timing=(1, -1, 0, 0)[i]), seed=i))
    for plant in plants:
        ex = simulate(cps, plant)
        rep = cps.check(ex)
        assert rep.ok, str(rep)
        _poses_inside(c, ex)


@pytest.mark.parametrize("target", [(1, 1), (-1, -1), (Q(1, 10), -2)])
def test_tight_against_the_adversary(target: Any) -> None:
    c = cert(target)
    adv = adversarial_spread(target, DEFAULT_PARAMS, step=0.05)
    for name, box in (("mt3", c.mt3_box), ("rest", c.final_box)):
        for coord, iv in box.coordinates().items():
            lo, hi = adv.extremes[name][coord]
            # every adversarial run is admissible: it never leaves the proved box …
            assert _f(iv.lo) - 1e-9 <= lo and hi <= _f(iv.hi) + 1e-9, (name, coord)
            # … and it gets close to every face (tightness ≤ 1.2 per coordinate)
            assert _f(iv.width) <= 1.2 * (hi - lo), (name, coord, _f(iv.width), hi - lo)


class _MaxForward:
    """An admissible plant pushing X' at rest: drive command early, stop command late, linear
    velocity at linspeed + ε and held through the stop's reaction time, exact turning."""

    name = "max-forward"

    def choose_time(self, kind: str, key: Any, lo: Q, hi: Q, lo_open: bool = False,
                    hi_open: bool = False) -> Q:
        step = (hi - lo) / 1000
        idx = key[-1] if kind in ("jitter", "delivery") else None
        if idx == 2:
            return lo + step if lo_open else lo
        if idx == 3:
            return hi - step if hi_open else hi
        return (lo + hi) / 2 if kind != "jitter" else Q(0)

    def actuate(self, key: Any, signal: str, phase: EnvelopePhase, before: Q
                ) -> PiecewisePolynomial:
        tm, r, v, e = phase.start.lo, phase.reaction_time, phase.target, phase.eps
        jump = r / 1000
        if signal == "lin_vel" and v > 0:
            pts = [(tm, before), (tm + jump, v + e)]
        elif signal == "lin_vel" and before > 0:
            pts = [(tm, before), (tm + r - jump, before), (tm + r, v)]
        else:
            pts = [(tm, before), (tm + jump, v)] if before != v else [(tm, before)]
        return PiecewisePolynomial.piecewise_linear(pts)


def test_rest_pose_can_leave_the_papers_mt3_box() -> None:
    """findings.md item 4, on an exact execution that passes CPS.check: the paper's box holds at
    mt3, not at rest — the robot keeps moving for up to reacTime."""
    c = cert((1, 1))
    cps = icreate_cps(c.target, DEFAULT_PARAMS)
    ex = simulate(cps, _MaxForward())
    assert cps.check(ex).ok
    _poses_inside(c, ex)
    recvs = [e for e in ex.trace.at(MOVABLEBASE) if e.is_receive]
    x, y, _ = ex.physics.pose(recvs[3].time + DEFAULT_PARAMS.reac_time)
    xp = (x + y) / arb(2).sqrt()
    assert xp > arb(_f(c.paper_box.xp.hi))          # outside the paper's box …
    assert xp <= arb(_f(c.final_box.xp.hi))          # … inside roscert's rest box
    x3, y3, _ = ex.physics.pose(recvs[3].time)
    assert (x3 + y3) / arb(2).sqrt() <= arb(_f(c.paper_box.xp.hi))   # at mt3 the paper holds


@pytest.mark.parametrize(("target", "measured"), [((-1, 1), (Q(-106, 100), Q(94, 100))),
                                                   ((-1, -1), (Q(-102, 100), Q(-99, 100))),
                                                   ((1, 1), (Q(105, 100), Q(94, 100)))])
def test_papers_measured_end_points_are_inside(target: Any, measured: tuple[Q, Q]) -> None:
    """Spec §5: the three measured end points fall inside the boxes at rest (defaults)."""
    box: PoseBox = cert(target).final_box
    assert box.x.contains(measured[0]) and box.y.contains(measured[1])


def test_hw_agent_checks_a_run_and_gives_an_envelope() -> None:
    c = cert((1, 1))
    cps = icreate_cps(c.target, DEFAULT_PARAMS)
    ex = simulate(cps, NominalPlant())
    spec = hw_agent(DEFAULT_PARAMS)
    evs = ex.trace.at(MOVABLEBASE)
    view = {"linear": ex.physics.lin_vel, "angular": ex.physics.omega}
    assert spec.check(view, evs) == []
    env = spec.envelope(evs)
    assert set(env) == {"linear", "angular"}
    # too fast while driving: breaks changesTo for the drive command
    t2 = evs[2].time
    fast = ex.physics.lin_vel.restricted_after(
        t2, PiecewisePolynomial.piecewise_linear([(t2, Q(0)), (t2 + Q(1, 20), Q(2, 10))]))
    bad = spec.check({"linear": fast, "angular": ex.physics.omega}, evs)
    assert any(v.axiom == "HwAgent.changesTo" for v in bad)


def test_a_long_processing_time_only_shifts_the_proof() -> None:
    # procTime delays every send of the block alike (once it exceeds sendTimeAcc, no send window
    # is clipped at T0): the boxes are the same, only later. The refinement's tolerance once
    # was shared over the whole span, idle wait included, so 10^1000 s left ~10^-1000 per second
    # and the proof ran for hours (found by the cert fuzz surface)
    def box(proc_time: Q) -> tuple[Any, ...]:
        c = certify_target((Q(1), Q(1)), DEFAULT_PARAMS.replace(proc_time=proc_time))
        assert c.label == "proved"
        b = c.final_box
        return b.x, b.y, b.theta, b.time.lo - proc_time, b.time.hi - proc_time

    assert box(Q(1)) == box(Q(10) ** 6) == box(Q(10) ** 1000)
