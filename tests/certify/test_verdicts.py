"""Issue 12's user-system cases: the pair with a too-short coordinator wait and the tutorial's
cart (a too-long drive, a missing stop) are refuted with runs that pass CPS.check."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction as Q

import pytest

from roscert.agents import PureHandler, SoftwareAgent
from roscert.certify import CertifiableSystem, Robot, StaysBelow
from roscert.cps import (
    CPSBuilder,
    DelayBounds,
    DeviceAgent,
    ExternalAgent,
    ExternalSend,
    NetworkModel,
)
from roscert.loe import Topic, mk_imm_mesg
from roscert.physics import PiecewisePolynomial, VelocityActuator
from roscert.robots.pair import pair_system


@pytest.mark.parametrize("wait", [Q(13, 2), Q(7), Q(15, 2)])
def test_pair_waits_too_short_are_refuted(wait):
    c = pair_system(wait=wait).certify()
    assert c.label == "refuted", c.reason
    assert c.counterexample is not None and c.counterexample_margin is not None
    assert c.counterexample_margin[1] < 0
    assert pair_system(wait=wait).cps.check(c.counterexample).ok


@dataclass(frozen=True)
class Cart:
    v: PiecewisePolynomial

    @property
    def x(self) -> PiecewisePolynomial:
        return self.v.integral(0)


class CartModel:
    def initial_signals(self):
        return {"v": Q(0)}

    def assemble(self, signals):
        return Cart(signals["v"])


SPEED, GO = Topic("SPEED", Q), Topic("GO", Q)


def cart_system(distance: Q, *, stop: bool = True) -> CertifiableSystem:
    """docs/tutorial.md's wall robot, driving ``distance`` (and stopping, unless ``stop`` is
    false)."""
    motor = VelocityActuator(SPEED, ("v",), components=lambda c: (c,), reac_time=Q(1, 5),
                             motor_prec=lambda c: (abs(c) / 20,), initial_cmd=Q(0))

    def program(d):
        return [(Q(0), Q(1, 5)), (d * 5, Q(0))] if stop else [(Q(0), Q(1, 5))]

    ctl = SoftwareAgent(PureHandler(GO, SPEED, program), None, (GO,), (SPEED,),
                        proc_time=Q(1, 1000), timing_acc=Q(1, 100))
    user = ExternalAgent((ExternalSend.at(Q(1, 10), mk_imm_mesg(GO, distance)),))
    cps = (CPSBuilder().add_topic(GO, SPEED).add_agent("USER", user).add_agent("CONTROLLER", ctl)
           .add_agent("MOTOR", DeviceAgent(motor, subscribes=(SPEED,),
                                           view=lambda c: {"v": c.v}, drives={"v": "v"}))
           .network(NetworkModel(DelayBounds(Q(1, 1000), Q(1, 100)), min_gap=Q(1, 10**6)))
           .physics(CartModel()).build())
    cart = Robot("MOTOR", position=lambda ph: ph.x, radius=Q(1, 5))
    return CertifiableSystem("cart", cps, (cart,), StaysBelow("MOTOR", Q(2)))


def test_a_cart_that_never_stops_is_refuted_not_an_error():
    s = cart_system(Q(3, 2), stop=False)
    c = s.certify()
    assert c.label == "refuted" and "never comes to rest within the horizon" in c.reason
    assert c.counterexample is not None and c.counterexample_at is not None
    # a prefix of a run: checked up to the instant the property breaks
    assert s.cps.check(c.counterexample, until=c.counterexample_at).ok
    assert c.counterexample_margin is not None and c.counterexample_margin[1] < 0


def test_the_cart_around_its_threshold():
    assert cart_system(Q(3, 2)).certify().label == "proved"
    bad = cart_system(Q(17, 10))
    c = bad.certify()
    assert c.label == "refuted" and bad.cps.check(c.counterexample).ok
