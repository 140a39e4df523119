"""The tutorial's cart with a periodic position sensor (issue 16): a bang-bang controller
(``BANG_BANG``) and a proportional one (``PROPORTIONAL``), shared by the closed-loop tests."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction as Q
from typing import Any

from roscert.agents import QInterval, SoftwareAgent
from roscert.certify import CertifiableSystem, Robot, StaysBelow
from roscert.cps import CPSBuilder, DelayBounds, DeviceAgent, NetworkModel, PeriodicSensor
from roscert.loe import Message, Topic, mk_imm_mesg
from roscert.physics import PiecewisePolynomial, RateLimitedActuator, VelocityActuator


@dataclass(frozen=True)
class Cart:
    v: PiecewisePolynomial

    @property
    def x(self) -> PiecewisePolynomial:
        return self.v.integral(0)


class CartModel:
    def initial_signals(self) -> dict[str, Q]:
        return {"v": Q(0)}

    def assemble(self, signals: Any) -> Cart:
        return Cart(signals["v"])


SPEED = Topic("SPEED", Q)
POS = Topic("POS", Q)
CRUISE, STOP_AT = Q(1, 5), Q(13, 10)
TRUE_MARGIN = Q(41629, 100000)   # hand derivation of issue 16


def position(physics: Cart) -> PiecewisePolynomial:
    return physics.x


class BangBang:
    """Cruise on the first reading; stop once a reading shows x >= 1.3, then stay quiet."""

    def handle(self, state: str, msg: Message) -> tuple[str, list[Message]]:
        r = msg.payload_on(POS)
        if r is None or state == "stopped":
            return state, []
        if r >= STOP_AT:
            return "stopped", [mk_imm_mesg(SPEED, Q(0))]
        if state == "idle":
            return "cruise", [mk_imm_mesg(SPEED, CRUISE)]
        return state, []


class Proportional:
    """speed = clip(k·(1.5 − reading), 0, 0.3), sent on every reading."""

    def handle(self, state: None, msg: Message) -> tuple[None, list[Message]]:
        r = msg.payload_on(POS)
        if r is None:
            return state, []
        return state, [mk_imm_mesg(SPEED, max(Q(0), min(Q(1) * (Q(3, 2) - r), Q(3, 10))))]


motor = VelocityActuator(SPEED, ("v",), components=lambda c: (c,), reac_time=Q(1, 5),
                         motor_prec=lambda c: (abs(c) / 20,), initial_cmd=Q(0))
sensor = PeriodicSensor(POS, position, period=Q(1, 10), delay=QInterval(Q(0), Q(1, 50)),
                        error=Q(1, 100), until=Q(12))
network = NetworkModel(DelayBounds(Q(1, 1000), Q(1, 100)), min_gap=Q(1, 10**6))
cart = Robot("MOTOR", position=position, radius=Q(1, 5))


def loop_cps(handler: Any, initial: Any, *, sensor_agent: DeviceAgent | None = None,
             actuator: Any = motor) -> Any:
    ctl = SoftwareAgent(handler, initial, (POS,), (SPEED,), proc_time=Q(1, 1000),
                        timing_acc=Q(1, 100))
    return (CPSBuilder().add_topic(POS, SPEED)
            .add_agent("SENSOR", sensor_agent or DeviceAgent(sensor, publishes=(POS,)))
            .add_agent("CONTROLLER", ctl)
            .add_agent("MOTOR", DeviceAgent(actuator, subscribes=(SPEED,),
                                            view=lambda c: {"v": c.v}, drives={"v": "v"}))
            .network(network).physics(CartModel()).build())


BANG_BANG = CertifiableSystem("sensor-cart", loop_cps(BangBang(), "idle"), (cart,),
                              StaysBelow("MOTOR", Q(2)))
PROPORTIONAL = CertifiableSystem("p-cart", loop_cps(Proportional(), None), (cart,),
                                 StaysBelow("MOTOR", Q(2)))


#: The streamed-command motor: the setpoint follows the latest command at 1 m/s², the speed
#: tracks it within 5 %.
streamed_motor = RateLimitedActuator(SPEED, ("v",), components=lambda c: (c,),
                                     max_accel=(Q(1),), rel_error=Q(1, 20), initial_cmd=Q(0))
PROPORTIONAL_STREAMED = CertifiableSystem(
    "p-cart-streamed", loop_cps(Proportional(), None, actuator=streamed_motor), (cart,),
    StaysBelow("MOTOR", Q(2)))
