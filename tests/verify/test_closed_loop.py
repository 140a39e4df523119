"""Closed-loop reachability of sampled-data feedback loops (issue 16): the kernel rule on the
cart with a periodic position sensor, the interval runs of handlers, and the verdicts."""

from __future__ import annotations

import dataclasses
from fractions import Fraction as Q

import pytest
from hypothesis import given
from hypothesis import strategies as st
from loop_cart import (
    BANG_BANG,
    POS,
    PROPORTIONAL,
    PROPORTIONAL_STREAMED,
    STOP_AT,
    TRUE_MARGIN,
    BangBang,
    Proportional,
    cart,
    loop_cps,
    position,
    sensor,
)

from roscert.agents import QInterval
from roscert.certify import CertifiableSystem, StaysBelow
from roscert.cps import CPSBuilder, DeviceAgent, ExternalAgent, ExternalSend
from roscert.errors import VerificationError
from roscert.loe import Topic, mk_imm_mesg
from roscert.sim import AdversarialPlant, Objective, simulate
from roscert.verify import closed_loop, prove_closed_loop
from roscert.verify._kernel._ivl import Ivl, cover


def _bang_bang_proof():
    return prove_closed_loop(closed_loop(BANG_BANG.cps, "MOTOR", position))


def test_bang_bang_cart_bound_is_the_hand_derived_one() -> None:
    proof = _bang_bang_proof()
    x, _ = proof.claim.extent()
    margin = Q(2) - cart.radius - x.hi
    # issue 16: within [0.41, 0.41629] m, never above the true margin
    assert Q(41, 100) <= margin <= TRUE_MARGIN
    assert proof.claim.horizon is None and proof.claim.invariant_at is not None


def test_proved_tube_contains_adversarial_runs() -> None:
    proof = _bang_bang_proof()
    top = proof.claim.extent()[0].hi
    cps = BANG_BANG.cps
    for bias in (-sensor.error, Q(0), sensor.error):
        agent = DeviceAgent(sensor.emission(bias), publishes=(POS,))
        biased = loop_cps(BangBang(), "idle", sensor_agent=agent)
        for timing in (1, -1):
            run = simulate(biased, AdversarialPlant(Objective({"v": 1}, timing), seed=1))
            assert cps.check(run).ok      # the same specs: sensor.check ignores the bias
            x = run.physics.x
            reached = max(x(t) for t in run.physics.v.knots)
            assert reached <= top
            assert x(Q(12)) >= STOP_AT - sensor.error   # it did drive up to the stop zone


def test_bang_bang_certifies_proved() -> None:
    cert = BANG_BANG.certify()
    assert cert.label == "proved", cert.summary()
    assert cert.proof is not None and cert.proof.margin == TRUE_MARGIN
    assert cert.to_json()["proof"]["margin_m"] == "41629/100000"


def test_p_controller_with_restarting_motor_is_refuted() -> None:
    cert = PROPORTIONAL.certify(search_budget=2, shrink_budget=10)
    assert cert.label == "refuted", cert.summary()
    assert cert.counterexample is not None and PROPORTIONAL.cps.check(cert.counterexample).ok
    assert cert.counterexample_margin is not None and cert.counterexample_margin[1] < 0


def test_loop_with_an_outside_agent_is_unknown_not_an_error() -> None:
    go = Topic("GO", Q)
    cps = BANG_BANG.cps
    b = CPSBuilder().add_topic(POS, cps.topics["SPEED"], go)
    for loc, a in cps.agents.items():
        b.add_agent(loc, a)
    b.add_agent("USER", ExternalAgent((ExternalSend.at(Q(1, 10), mk_imm_mesg(go, Q(1))),)))
    b.add_agent("LISTENER", DeviceAgent(cps.agents["MOTOR"].spec, subscribes=(go,)))
    with pytest.raises(VerificationError, match="outside the loop"):
        closed_loop(b.network(cps.network).physics(cps.physics).build(), "MOTOR", position)


def test_sensor_must_measure_the_robots_position() -> None:
    with pytest.raises(VerificationError, match="measure"):
        closed_loop(BANG_BANG.cps, "MOTOR", lambda p: p.x)
    other = CertifiableSystem("other", BANG_BANG.cps,
                              (dataclasses.replace(cart, position=lambda p: p.x),),
                              StaysBelow("MOTOR", Q(2)))
    cert = other.certify(refute=False)
    assert cert.label == "unknown" and "measure" in cert.reason


def test_cover_splits_at_the_branch_with_the_right_open_ends() -> None:
    def run(r: Ivl):
        return BangBang().handle("cruise", mk_imm_mesg(POS, r))

    paths = cover(Ivl(Q(6, 5), Q(7, 5)), run, min_width=Q(1, 100))
    boxes = sorted(((b.lo, b.hi, b.lo_open, b.hi_open), out[0]) for b, out in paths)
    assert boxes == [((Q(6, 5), STOP_AT, False, True), "cruise"),
                     ((STOP_AT, Q(7, 5), False, False), "stopped")]


@given(st.fractions(Q(0), Q(2), max_denominator=1000),
       st.fractions(Q(0), Q(1, 2), max_denominator=1000),
       st.fractions(Q(0), Q(1), max_denominator=1000))
def test_cover_contains_every_concrete_output(lo: Q, width: Q, where: Q) -> None:
    box = Ivl(lo, lo + width)
    r = lo + width * where

    def run(b: Ivl):
        return Proportional().handle(None, mk_imm_mesg(POS, b))[1][0].payload

    concrete = Proportional().handle(None, mk_imm_mesg(POS, r))[1][0].payload
    hits = [out for b, out in cover(box, run, min_width=Q(1, 100))
            if (b.lo < r or (b.lo == r and not b.lo_open))
            and (r < b.hi or (r == b.hi and not b.hi_open))]
    assert hits
    assert any((o.lo <= concrete <= o.hi) if isinstance(o, Ivl) else o == concrete
               for o in hits)


def test_interval_refuses_truth_values_and_floats() -> None:
    with pytest.raises(VerificationError, match="truth value"):
        bool(Ivl(Q(0), Q(1)))
    with pytest.raises(VerificationError, match="float"):
        float(Ivl(Q(0), Q(1)))
    with pytest.raises(VerificationError, match="may be 0"):
        Q(1) / Ivl(Q(-1), Q(1))
    assert Ivl(Q(0), Q(1)) < Q(2) and not Ivl(Q(3), Q(4)) < Q(2)
    assert QInterval(Q(0), Q(1)).width == 1


def test_rate_limited_motor_tube_contains_simulated_runs() -> None:
    proof = prove_closed_loop(closed_loop(PROPORTIONAL_STREAMED.cps, "MOTOR", position))
    claim = proof.claim
    assert claim.horizon is not None   # commands stay > 0: the robot may still creep at the end
    for plant in ("nominal", "random", AdversarialPlant(Objective({"v": 1}, 1), seed=3),
                  AdversarialPlant(Objective({"v": -1}, -1), seed=3)):
        run = simulate(PROPORTIONAL_STREAMED.cps, plant, seed=2)
        x = run.physics.x
        for p in claim.pieces:
            for t in (p.time.lo, (p.time.lo + p.time.hi) / 2, p.time.hi):
                assert p.x.lo <= x(t) <= p.x.hi, (t, x(t), p)


def test_rate_limited_loop_is_unknown_over_the_horizon() -> None:
    cert = PROPORTIONAL_STREAMED.certify(refute=False)
    assert cert.label == "unknown", cert.summary()
    assert "covers t <=" in cert.reason
