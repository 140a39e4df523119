"""A whole loop on a real roscore: controller → driver adapter → simulated robot → /odom."""

from __future__ import annotations

import time
from fractions import Fraction

import pytest

from roscert.agents import PureHandler, QInterval, SoftwareAgent
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import EventKind, Topic
from roscert.physics import VelocityActuator, polar_components
from roscert.ros._convert import bind, pose_stamped_cart2d
from roscert.ros._loop import LiveLoop, LoopNames
from roscert.ros._monitor import MonitorBounds, OdomBox
from roscert.ros._ros1 import Ros1Transport
from roscert.sim import make_plant

pytestmark = pytest.mark.ros

TARGET = Topic("TARGETPOS", Cart2D)
VEL = Topic("VELOCITY", Polar2D)


def _drive_straight(c: Cart2D[Fraction]) -> list[tuple[Fraction, Polar2D[Fraction]]]:
    # a tiny test program: drive along x at 1/2 m/s, stop after x/v seconds
    v = Fraction(1, 2)
    return [(Fraction(0), Polar2D(v, Fraction(0))), (c.x / v, Polar2D(Fraction(0), Fraction(0)))]


def test_live_loop_reaches_target_and_records_one_trace(ros1: Ros1Transport) -> None:
    agent = SoftwareAgent(PureHandler(TARGET, VEL, _drive_straight), None, (TARGET,), (VEL,),
                          Fraction(1, 1000), Fraction(5, 1000))
    act = VelocityActuator(VEL, ("linear", "angular"), polar_components, Fraction(1, 20),
                           lambda cmd: (Fraction(0), Fraction(0)), Polar2D(Fraction(0), Fraction(0)))
    names = LoopNames(goal="/l1/goal", velocity="/l1/vel", cmd_vel="/l1/cmd_vel", odom="/l1/odom",
                      heartbeat="/l1/hb")
    loop = LiveLoop(ros1, agent, target_topic=TARGET, velocity_topic=VEL, actuator=act,
                    plant=make_plant("nominal"), names=names,
                    bounds=MonitorBounds(delivery=QInterval(Fraction(0), Fraction(1, 20)),
                                         odometry=OdomBox(QInterval(-1, 1), QInterval(-1, 1))))
    goal = bind(TARGET, "/l1/goal", pose_stamped_cart2d())
    ros1.advertise(goal)
    assert ros1.wait_for_subscribers(goal, 1, 5)
    ros1.publish(goal, goal.to_ros(Cart2D(Fraction(1, 4), Fraction(0))))
    time.sleep(0.9)
    loop.poll()
    loop.close()
    trace = loop.trace()
    sw = list(trace.at("SWNODE"))
    assert [e.kind for e in sw] == [EventKind.RECEIVE, EventKind.SEND, EventKind.SEND]
    hw = list(trace.at("MOVABLEBASE"))
    assert [e.message.payload for e in hw] == [Polar2D(Fraction(1, 2), 0), Polar2D(0, 0)]
    assert [e.cause for e in hw] == [sw[1].ref, sw[2].ref]
    # the robot drove 1/2 m/s for 1/2 s (plus the symmetric 1/20 s ramps): x ≈ 1/4 m
    x_end = loop.odometry[-1][1].x
    assert abs(x_end - Fraction(1, 4)) < Fraction(2, 100), float(x_end)
    assert loop.odometry[-1][1].v == 0
    v = loop.verdict()
    assert v.valid, v.breaches
    assert v.checked_receives == 2 and v.checked_sends == 2 and v.checked_odometry > 5
    assert v.unchecked_receives == 1  # the goal from this test's publisher (an outside peer)
