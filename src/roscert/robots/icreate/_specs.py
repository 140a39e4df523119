"""The iCreate CPS ``icreateMoveToLoc`` (spec §2.3): the hardware agent ``HwAgent`` (§2.2), the
external agent, the network model, and the assembled :class:`~roscert.cps.CPS`."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert.agents import QInterval
from roscert.cps import (
    CPS,
    CPSBuilder,
    DelayBounds,
    DeviceAgent,
    ExternalAgent,
    ExternalSend,
    NetworkModel,
)
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import mk_imm_mesg
from roscert.physics import ICreate, UnicycleModel, VelocityActuator, check_icreate_physics
from roscert.physics import polar_components as _polar_components
from roscert.robots.icreate._params import DEFAULT_PARAMS, ICreateParams
from roscert.robots.icreate._program import TARGETPOS, VELOCITY, controller, doubling_controller

Q = Fraction

MOVABLEBASE = "MOVABLEBASE"
"""Location of the robot and its driver (``DeviceSemantics (identity view) HwAgent``)."""
SWNODE = "SWNODE"
"""Location of the controller (``SwSemantics ControllerNode``)."""
EXTERNALCMD = "EXTERNALCMD"
"""Location of the user who sends the target (``externalCmdSemantics``)."""


@dataclass(frozen=True)
class _MotorPrecOf:
    params: ICreateParams

    def __call__(self, cmd: Polar2D[Fraction]) -> tuple[Fraction, Fraction]:
        return self.params.eps(cmd)


def hw_agent(params: ICreateParams) -> VelocityActuator:
    """ROSCoq ``HwAgent`` (spec §2.2): after the latest ``VELOCITY`` command ``(v, ω)`` received at
    ``tm`` (default ``initialVel = (0, 0)`` at 0), ``changesTo(linVel, tm, t, v, reacTime, ε_v)``
    and ``changesTo(omega, tm, t, ω, reacTime, ε_ω)`` with independent witnesses, and every event
    is a receive. A :class:`~roscert.agents.DeviceSpec`: ``check`` decides it on a run,
    ``envelope`` gives the allowed signals (signals ``"linear"`` m/s, ``"angular"`` rad/s)."""
    return VelocityActuator(VELOCITY, ("linear", "angular"), _polar_components, params.reac_time,
                            _MotorPrecOf(params), Polar2D(Q(0), Q(0)))


def _view(ic: ICreate) -> dict[str, Any]:
    """The identity ``DeviceView``: the iCreate's ``linVel`` and ``omega`` signals."""
    return {"linear": ic.lin_vel, "angular": ic.omega}


def hw_device(params: ICreateParams) -> DeviceAgent:
    """``MOVABLEBASE``'s agent: :func:`hw_agent` seeing the iCreate's velocities, subscribed to
    ``VELOCITY``, driving the physical model's ``lin_vel`` and ``omega``."""
    return DeviceAgent(hw_agent(params), subscribes=(VELOCITY,), view=_view,
                       drives={"linear": "lin_vel", "angular": "omega"})


def external_agent(target: Cart2D[Fraction], window: QInterval) -> ExternalAgent:
    """``EXTERNALCMD`` (``externalCmdSemantics``): one send of ``target`` on ``TARGETPOS`` (at a
    time in ``window``, seconds) and no other event."""
    return ExternalAgent((ExternalSend(window, mk_imm_mesg(TARGETPOS, target)),))


def delivery_bounds(params: ICreateParams) -> DelayBounds[Fraction]:
    """``accDelDelay``: ``|δ − expectedDelivDelay| ≤ delivDelayVar``, intersected with ``δ > 0``
    (a receive follows its send, ``globalCausal``)."""
    lo = params.expected_deliv_delay - params.deliv_delay_var
    hi = params.expected_deliv_delay + params.deliv_delay_var
    if lo > 0:
        return DelayBounds(lo, hi)
    return DelayBounds(Q(0), hi, lo_open=True)


def network_model(params: ICreateParams) -> NetworkModel:
    """``EOReliableDelivery`` with :func:`delivery_bounds` on every link and ``minGap``."""
    return NetworkModel(delivery_bounds(params), params.min_gap)


def icreate_cps(target: Cart2D[Fraction], params: ICreateParams, *, doubling: bool = False,
                send_window: QInterval | None = None) -> CPS:
    """The CPS ``icreateMoveToLoc`` for one target: ``MOVABLEBASE`` (:func:`hw_device`),
    ``SWNODE`` (:func:`~roscert.robots.icreate.controller`, or the doubling-delay controller of
    §2.6 with ``doubling=True``), ``EXTERNALCMD`` (:func:`external_agent`, default send window
    ``[1/10, 1/10]`` s), the network model, and the iCreate physics."""
    window = send_window if send_window is not None else QInterval.point(Q(1, 10))
    sw = doubling_controller(params) if doubling else controller(params)
    return (CPSBuilder()
            .add_topic(VELOCITY, TARGETPOS)
            .add_agent(MOVABLEBASE, hw_device(params))
            .add_agent(SWNODE, sw)
            .add_agent(EXTERNALCMD, external_agent(target, window))
            .network(network_model(params))
            .physics(UnicycleModel(), check=check_icreate_physics)
            .build())


def ros_example(params: ICreateParams | None = None) -> Any:
    """What ``roscert run icreate`` needs (:class:`roscert.ros.RosExample`): the controller, its
    topics, the ``HwAgent`` spec (for a simulated robot) and the admissible delivery delays
    ``[max(0, expected − var), expected + var]`` (seconds) the runtime monitor checks."""
    from roscert.ros import RosExample

    p = params if params is not None else DEFAULT_PARAMS
    lo = max(Q(0), p.expected_deliv_delay - p.deliv_delay_var)
    return RosExample(controller(p), TARGETPOS, VELOCITY, hw_agent(p),
                      QInterval(lo, p.expected_deliv_delay + p.deliv_delay_var))
