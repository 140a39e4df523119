"""Small generic CPSs for the simulator tests: a ping-pong pair and a 1-D-commanded unicycle."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction as F

import pytest

from roscert.agents import PureHandler, SoftwareAgent
from roscert.cps import (
    CPS,
    CPSBuilder,
    DelayBounds,
    DeviceAgent,
    ExternalAgent,
    ExternalSend,
    NetworkModel,
)
from roscert.geometry import Polar2D
from roscert.loe import Message, Topic, mk_delayed_mesg, mk_imm_mesg
from roscert.physics import (
    ICreate,
    UnicycleModel,
    VelocityActuator,
    check_icreate_physics,
    polar_components,
)

PING = Topic("ping", int)
PONG = Topic("pong", int)
TARGET = Topic("target", F)
VELOCITY = Topic("velocity", Polar2D)


@dataclass(frozen=True)
class Bouncer:
    """Answers ``n`` with ``n + 1`` (after ``delay``) until ``limit``; counts answers in its state."""

    out: Topic
    limit: int
    delay: F

    def handle(self, state: int, msg: Message) -> tuple[int, list[Message]]:
        n = msg.payload
        if n >= self.limit:
            return state, []
        return state + 1, [mk_delayed_mesg(self.out, n + 1, self.delay)]


def ping_pong(limit: int = 20, kicks: int = 1,
              sends: tuple[ExternalSend, ...] | None = None) -> CPS:
    b = CPSBuilder().add_topic(PING, PONG)
    b.add_agent("A", SoftwareAgent(Bouncer(PING, limit, F(1, 10)), 0, (PONG,), (PING,),
                                   F(1, 20), F(1, 100)))
    b.add_agent("B", SoftwareAgent(Bouncer(PONG, limit, F(0)), 0, (PING,), (PONG,),
                                   F(1, 20), F(1, 100)))
    if sends is None:
        sends = tuple(ExternalSend.at(1 + 10 * k, mk_imm_mesg(PONG, 0)) for k in range(kicks))
    b.add_agent("ext", ExternalAgent(sends))
    b.network(NetworkModel(DelayBounds(F(1, 100), F(1, 20)), min_gap=F(1, 1000)))
    return b.build()


def motor_prec(cmd: Polar2D[F]) -> tuple[F, F]:
    return (abs(cmd.rad) / 20, abs(cmd.theta) / 20)


def drive_program(speed: F, turn: F):
    def program(x: F) -> list[tuple[F, Polar2D[F]]]:
        return [(F(0), Polar2D(F(0), turn)), (F(1), Polar2D(F(0), F(0))),
                (F(1), Polar2D(speed, F(0))), (abs(x) / speed, Polar2D(F(0), F(0)))]
    return program


def robot_cps(target: F = F(1), reac: F = F(1, 5), targets: int = 1) -> CPS:
    actuator = VelocityActuator(VELOCITY, ("linear", "angular"), polar_components, reac,
                                motor_prec, Polar2D(F(0), F(0)))
    b = CPSBuilder().add_topic(TARGET, VELOCITY)
    b.add_agent("sw", SoftwareAgent(PureHandler(TARGET, VELOCITY, drive_program(F(1, 2), F(1, 2))),
                                    None, (TARGET,), (VELOCITY,), F(1, 100), F(1, 100)))
    b.add_agent("robot", DeviceAgent(actuator, (VELOCITY,), (),
                                     view=lambda ic: {"linear": ic.lin_vel, "angular": ic.omega},
                                     drives={"linear": "lin_vel", "angular": "omega"}))
    b.add_agent("ext", ExternalAgent(tuple(
        ExternalSend.at(1 + 20 * k, mk_imm_mesg(TARGET, target)) for k in range(targets))))
    b.network(NetworkModel(DelayBounds.around(F(1, 20), F(1, 50)), min_gap=F(1, 1000)))
    b.physics(UnicycleModel(), check_icreate_physics)
    return b.build()


@pytest.fixture
def pingpong() -> CPS:
    return ping_pong()


@pytest.fixture
def robot() -> CPS:
    return robot_cps()


__all__ = ["ICreate", "ping_pong", "robot_cps"]
