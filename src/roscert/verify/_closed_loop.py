"""TRUSTED — from a CPS with a periodic sensor to the closed-loop kernel rule's input
(:class:`~roscert.verify.SampledLoop`).

Review note (trusted base, like ``_cps_reach.py``): the mapping is sound only under the
conditions it checks, each refused with a :class:`~roscert.errors.VerificationError` naming the
location or field (the certifier turns it into an ``unknown`` verdict with the reason):

* the network is ``EOReliableDelivery``; no agent uses the legacy semantics;
* the CPS is exactly the loop: one :class:`~roscert.cps.PeriodicSensor` device, one software
  agent subscribing to the sensor's topic only and publishing one topic, and the robot's
  actuator device subscribing to that topic only (no other agents: their messages would be
  inputs the rule does not model);
* the sensor's view is the identity and its ``measure`` is the very function the robot's
  ``position`` is (tied by construction: the rule bounds the position the property talks about);
* the actuator is a one-signal :class:`~roscert.physics.VelocityActuator` or
  :class:`~roscert.physics.RateLimitedActuator` (a robot on a line,
  ``x' = v`` from ``x(0) = 0``, the same modelling assumption as :func:`cps_schedules`).

Times: reading ``i`` is sent in ``t_i + delay`` and delivered after ``[lo, hi]`` of its link
(``δ > 0``), so the controller receives it in ``t_i + [delay.lo + max(0, lo), delay.hi + hi]``.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from typing import Any

from roscert.agents import QInterval, SoftwareAgent
from roscert.cps import CPS, DeviceAgent, PeriodicSensor
from roscert.cps._parts import _identity
from roscert.errors import VerificationError
from roscert.loe import Loc
from roscert.physics import RateLimitedActuator, VelocityActuator
from roscert.verify._kernel._sampled import SampledLoop

__all__ = ["closed_loop", "periodic_sensors"]

Q = Fraction


def periodic_sensors(cps: CPS) -> list[Loc]:
    """The locations of the CPS's periodic sensors."""
    return [loc for loc, a in cps.agents.items()
            if isinstance(a, DeviceAgent) and isinstance(a.spec, PeriodicSensor)]


def _only(cps: CPS, loc: Loc, what: str, topic: Any) -> Loc:
    subs = [r for r in cps.subscribers(topic) if r != loc]
    if len(subs) != 1:
        raise VerificationError(f"topic {topic.name!r} has {len(subs)} subscribers",
                                field=f"topic {topic.name}", allowed=f"exactly one ({what})")
    return subs[0]


def closed_loop(cps: CPS, robot: Loc, position: Callable[[Any], Any]) -> SampledLoop:
    """The :class:`SampledLoop` of ``cps`` for the line robot at ``robot`` whose position the
    property reads with ``position`` (module notes)."""
    if not cps.network.reliable:
        raise VerificationError("the network is not EOReliableDelivery: a reading or a command "
                                "may be lost", field="network.reliable", allowed="True")
    if cps.legacy:
        raise VerificationError("an agent uses the legacy single-send semantics",
                                field="legacy", allowed="SwSemantics")
    sensors = periodic_sensors(cps)
    if len(sensors) != 1:
        raise VerificationError(f"{len(sensors)} periodic sensors", field="sensors",
                                allowed="exactly one PeriodicSensor")
    s_loc = sensors[0]
    s_agent = cps.agents[s_loc]
    assert isinstance(s_agent, DeviceAgent) and isinstance(s_agent.spec, PeriodicSensor)
    sensor = s_agent.spec
    if s_agent.view is not _identity or s_agent.subscribes or \
            tuple(s_agent.publishes) != (sensor.topic,):
        raise VerificationError(f"sensor {s_loc!r} must publish {sensor.topic.name} only and "
                                f"see the whole physics", field=f"{s_loc}.view",
                                allowed="DeviceAgent(sensor, publishes=(topic,)) (default view)")
    if sensor.measure is not position:
        raise VerificationError(f"sensor {s_loc!r} measures a function other than robot "
                                f"{robot!r}'s position", field=f"{s_loc}.measure",
                                allowed="the same function as Robot(position=...)")
    c_loc = _only(cps, s_loc, "the controller", sensor.topic)
    ctl = cps.agents[c_loc]
    if not isinstance(ctl, SoftwareAgent) or tuple(ctl.subscribes) != (sensor.topic,) or \
            len(ctl.publishes) != 1:
        raise VerificationError(f"{c_loc!r} must be a software agent reading "
                                f"{sensor.topic.name} only and publishing one topic",
                                field=f"{c_loc}", allowed="the loop's controller")
    cmd = ctl.publishes[0]
    m_loc = _only(cps, c_loc, "the robot's actuator", cmd)
    if m_loc != robot:
        raise VerificationError(f"the controller's commands go to {m_loc!r}, not to the robot "
                                f"{robot!r}", field=f"{c_loc}.publishes", allowed=str(robot))
    m_agent = cps.agents[m_loc]
    if not isinstance(m_agent, DeviceAgent) or \
            not isinstance(m_agent.spec, VelocityActuator | RateLimitedActuator) \
            or len(m_agent.spec.signals) != 1 or tuple(m_agent.subscribes) != (cmd,) \
            or m_agent.publishes or m_agent.spec.topic != cmd:
        raise VerificationError(f"{m_loc!r} must be a one-signal VelocityActuator receiving "
                                f"{cmd.name} only", field=f"{m_loc}.spec",
                                allowed="VelocityActuator or RateLimitedActuator (a line)")
    extra = set(cps.agents) - {s_loc, c_loc, m_loc}
    if extra:
        raise VerificationError(f"agents {sorted(map(str, extra))} are outside the loop",
                                field="agents", allowed="sensor, controller, actuator only")
    b1 = cps.network.bounds(s_loc, c_loc)
    b2 = cps.network.bounds(c_loc, m_loc)
    assert b1.hi is not None and b2.hi is not None
    to_ctl = QInterval(sensor.delay.lo + max(Q(0), b1.lo), sensor.delay.hi + b1.hi)
    if to_ctl.width >= sensor.period:
        raise VerificationError(f"readings reach the controller within {to_ctl} s of sampling, "
                                f"wider than the period", field=f"{s_loc}.delay",
                                allowed=f"a window narrower than {sensor.period} s")
    return SampledLoop(ctl, sensor.topic, cmd, sensor.payload, tuple(sensor.samples()),
                       sensor.period, sensor.error, to_ctl, m_agent.spec,
                       QInterval(b2.lo, b2.hi))
