"""The cart CPS of soundness audit F8, shared by the verify tests: a user sends ``GO 1`` at
0.1 s and ``GO 1/2`` at a time in ``second_go``; a controller turns each ``GO`` into the speed
commands of ``program`` (delays in seconds, speeds in m/s) for a velocity actuator (``reacTime``
0.2 s, accuracy 5 % of the command) that drives the cart's ``x``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert.agents import PureHandler, QInterval, SoftwareAgent
from roscert.cps import (
    CPS,
    CPSBuilder,
    DelayBounds,
    DeviceAgent,
    ExternalAgent,
    ExternalSend,
    NetworkModel,
)
from roscert.loe import Topic, mk_imm_mesg
from roscert.physics import VelocityActuator

Q = Fraction
SPEED, GO = Topic("SPEED", Q), Topic("GO", Q)
Program = Callable[[Fraction], list[tuple[Fraction, Fraction]]]

WIDE = QInterval(Q(1, 5), Q(51, 10))
"""The window of the second ``GO`` (seconds): it may be sent before or after the first stop."""


@dataclass(frozen=True)
class Cart:
    v: Any

    @property
    def x(self) -> Any:
        return self.v.integral(0)


class CartModel:
    def initial_signals(self) -> dict[str, Fraction]:
        return {"v": Q(0)}

    def assemble(self, signals: Any) -> Cart:
        return Cart(signals["v"])


def motor() -> DeviceAgent:
    spec = VelocityActuator(SPEED, ("v",), components=lambda c: (c,), reac_time=Q(1, 5),
                            motor_prec=lambda c: (abs(c) / 20,), initial_cmd=Q(0))
    return DeviceAgent(spec, subscribes=(SPEED,), view=lambda cart: {"v": cart.v},
                       drives={"v": "v"})


def controller(program: Program, go: Topic = GO) -> SoftwareAgent:
    return SoftwareAgent(PureHandler(go, SPEED, program), None, (go,), (SPEED,),
                         proc_time=Q(1, 1000), timing_acc=Q(1, 100))


NETWORK = NetworkModel(DelayBounds(Q(1, 1000), Q(1, 100)), min_gap=Q(1, 10**6))


def cart_cps(program: Program, second_go: QInterval) -> CPS:
    user = ExternalAgent((ExternalSend.at(Q(1, 10), mk_imm_mesg(GO, Q(1))),
                          ExternalSend(second_go, mk_imm_mesg(GO, Q(1, 2)))))
    return (CPSBuilder().add_topic(GO, SPEED).add_agent("USER", user)
            .add_agent("CONTROLLER", controller(program)).add_agent("MOTOR", motor())
            .network(NETWORK).physics(CartModel()).build())
