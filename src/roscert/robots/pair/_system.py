"""Two iCreates and one coordinator (the paper's future work, §7: "a system of 2 iCreate robots
… the type iCreate × iCreate"), built only from roscert's public API.

Layout (world frame, metres): robot ``A`` starts at ``(0, 0)`` facing east and is sent to
``(3/2, 0)``; robot ``B`` starts at ``(3/4, −3/4)`` facing north and is sent to ``(3/4, 3/4)``.
Their straight paths cross at ``(3/4, 0)``. Each robot is the single-robot example exactly: the
iCreate ``HwAgent`` and controller (``robotPureProgam``) of :mod:`roscert.robots.icreate` with its
parameters, on its own pair of topics; the network model is the iCreate's on every link.

The coordinator receives ``GO`` from the user and sends ``A`` its target at once and ``B`` its
target after ``wait`` seconds (ROSCoq header delay). :func:`certified_wait` computes the wait
from A's program: the latest time at which A can be at rest, counted from the coordinator's
send, plus the coordinator's own send-time and delivery spread — so ``B``'s controller receives
its target only after ``A`` has stopped. The proof does not trust this arithmetic: it bounds
both robots' positions at every time and checks the distance. The mutant coordinator
(``wait = 0``) does not wait; its property is refuted by a concrete, checked, shrunk run.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert.agents import PureHandler, SoftwareAgent
from roscert.certify import CertifiableSystem, KeepApart, Robot
from roscert.cps import CPS, CPSBuilder, DeviceAgent, ExternalAgent, ExternalSend
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import Message, Topic, Violation, mk_delayed_mesg, mk_imm_mesg
from roscert.physics import ICreate, PiecewisePolynomial, check_icreate_physics
from roscert.robots.icreate import (
    DEFAULT_PARAMS,
    GoToPoint,
    ICreateParams,
    delivery_bounds,
    hw_agent,
    network_model,
    robot_pure_program,
)
from roscert.verify import Placement

Q = Fraction

GO = Topic("GO", int)
"""The user's start signal (payload: a run number)."""
TARGETPOS_A = Topic("TARGETPOS_A", Cart2D)
TARGETPOS_B = Topic("TARGETPOS_B", Cart2D)
VELOCITY_A = Topic("VELOCITY_A", Polar2D)
VELOCITY_B = Topic("VELOCITY_B", Polar2D)

EXTERNALCMD = "EXTERNALCMD"
COORDINATOR = "COORDINATOR"
SWNODE_A, SWNODE_B = "SWNODE_A", "SWNODE_B"
BASE_A, BASE_B = "MOVABLEBASE_A", "MOVABLEBASE_B"

PLACEMENT_A = Placement(Q(0), Q(0), Q(1), Q(0))
"""A starts at the world origin facing east."""
PLACEMENT_B = Placement(Q(3, 4), Q(-3, 4), Q(0), Q(1))
"""B starts at (3/4, −3/4) facing north (a quarter turn)."""
TARGET_A = Cart2D(Q(3, 2), Q(0))
"""A's target relative to its start (world (3/2, 0))."""
TARGET_B = Cart2D(Q(3, 2), Q(0))
"""B's target relative to its start (world (3/4, 3/4))."""
RADIUS = Q(17, 100)
"""iRobot Create body radius, metres (34 cm diameter)."""
CLEARANCE = Q(1, 10)
"""The property: the two bodies never come closer than this, metres."""
GO_TIME = Q(1, 10)
"""When the user sends ``GO``, seconds."""
SAMPLE_STEP = Q(1, 4)
"""Time index of the proved tubes, seconds."""


def certified_wait(params: ICreateParams = DEFAULT_PARAMS, target_a: Cart2D[Fraction] = TARGET_A
                   ) -> Fraction:
    """How long the coordinator waits before sending ``B`` its target (seconds): A's controller
    receives its target within ``δ_hi`` of the send, sends its last stop within ``procTime +
    D_3 + sendTimeAcc`` (``D_3`` = the sum of A's program delays, computed exactly), the robot
    receives it within ``δ_hi`` and obeys it within ``reacTime``; B's target send may be
    ``2·sendTimeAcc`` early relative to A's and delivered ``δ_hi − δ_lo`` faster."""
    p = params
    d = delivery_bounds(p)
    total = sum((dl for dl, _ in robot_pure_program(target_a, p)), Q(0))
    a_rest = d.hi + p.proc_time + total + p.send_time_acc + d.hi + p.reac_time
    return a_rest + 2 * p.send_time_acc + (d.hi - d.lo)


@dataclass(frozen=True)
class Coordinator:
    """The coordinator's program (``delayedLift2Mesg``): on ``GO`` send ``A`` its target now and
    ``B`` its target ``wait`` seconds later."""

    target_a: Cart2D[Fraction]
    target_b: Cart2D[Fraction]
    wait: Fraction

    def handle(self, state: None, msg: Message) -> tuple[None, list[Message]]:
        if msg.payload_on(GO) is None:
            return state, []
        return state, [mk_imm_mesg(TARGETPOS_A, self.target_a),
                       mk_delayed_mesg(TARGETPOS_B, self.target_b, self.wait)]


@dataclass(frozen=True)
class PairPhysics:
    """``iCreate × iCreate``: each robot in its own frame (start at the origin, heading 0)."""

    a: ICreate
    b: ICreate


@dataclass(frozen=True)
class PairModel:
    """The physical model: actuated ``lin_vel_a``, ``omega_a``, ``lin_vel_b``, ``omega_b``
    (all 0 at time 0); :meth:`assemble` integrates each robot's unicycle."""

    def initial_signals(self) -> dict[str, Fraction]:
        return {f"{s}_{r}": Q(0) for r in ("a", "b") for s in ("lin_vel", "omega")}

    def assemble(self, signals: Mapping[str, PiecewisePolynomial]) -> PairPhysics:
        return PairPhysics(ICreate.from_velocities(signals["lin_vel_a"], signals["omega_a"]),
                           ICreate.from_velocities(signals["lin_vel_b"], signals["omega_b"]))


def check_pair_physics(ph: PairPhysics) -> list[Violation]:
    """The iCreate model constraints on both robots."""
    return ([Violation(v.axiom + "[A]", v.events, v.reason) for v in check_icreate_physics(ph.a)]
            + [Violation(v.axiom + "[B]", v.events, v.reason) for v in check_icreate_physics(ph.b)])


def _view_a(ph: PairPhysics) -> dict[str, Any]:
    return {"linear": ph.a.lin_vel, "angular": ph.a.omega}


def _view_b(ph: PairPhysics) -> dict[str, Any]:
    return {"linear": ph.b.lin_vel, "angular": ph.b.omega}


def _position_a(ph: PairPhysics) -> Any:
    return ph.a.position


def _position_b(ph: PairPhysics) -> Any:
    return ph.b.position


def pair_cps(params: ICreateParams = DEFAULT_PARAMS, *, wait: Fraction | None = None) -> CPS:
    """The two-robot CPS; ``wait`` defaults to :func:`certified_wait` (``0``: the mutant)."""
    p = params
    w = certified_wait(p) if wait is None else wait
    hw = hw_agent(p)
    base_a = DeviceAgent(dataclasses.replace(hw, topic=VELOCITY_A), subscribes=(VELOCITY_A,),
                         view=_view_a, drives={"linear": "lin_vel_a", "angular": "omega_a"})
    base_b = DeviceAgent(dataclasses.replace(hw, topic=VELOCITY_B), subscribes=(VELOCITY_B,),
                         view=_view_b, drives={"linear": "lin_vel_b", "angular": "omega_b"})
    ctrl_a = SoftwareAgent(PureHandler(TARGETPOS_A, VELOCITY_A, GoToPoint(p)), None,
                           (TARGETPOS_A,), (VELOCITY_A,), p.proc_time, p.send_time_acc)
    ctrl_b = SoftwareAgent(PureHandler(TARGETPOS_B, VELOCITY_B, GoToPoint(p)), None,
                           (TARGETPOS_B,), (VELOCITY_B,), p.proc_time, p.send_time_acc)
    coord = SoftwareAgent(Coordinator(TARGET_A, TARGET_B, Q(w)), None, (GO,),
                          (TARGETPOS_A, TARGETPOS_B), p.proc_time, p.send_time_acc)
    user = ExternalAgent((ExternalSend.at(GO_TIME, mk_imm_mesg(GO, 1)),))
    return (CPSBuilder()
            .add_topic(GO, TARGETPOS_A, TARGETPOS_B, VELOCITY_A, VELOCITY_B)
            .add_agent(EXTERNALCMD, user)
            .add_agent(COORDINATOR, coord)
            .add_agent(SWNODE_A, ctrl_a).add_agent(SWNODE_B, ctrl_b)
            .add_agent(BASE_A, base_a).add_agent(BASE_B, base_b)
            .network(network_model(p))
            .physics(PairModel(), check=check_pair_physics)
            .build())


def pair_system(params: ICreateParams = DEFAULT_PARAMS, *, wait: Fraction | None = None,
                clearance: Fraction = CLEARANCE, sample_step: Fraction = SAMPLE_STEP
                ) -> CertifiableSystem:
    """The certifiable two-robot system: :func:`pair_cps`, both robots (radius
    :data:`RADIUS`, placements :data:`PLACEMENT_A`/:data:`PLACEMENT_B`) and
    ``KeepApart(A, B, clearance)``."""
    from roscert.robots.icreate import params_json

    name = "pair" if wait is None else f"pair(wait={wait})"
    return CertifiableSystem(
        name, pair_cps(params, wait=wait),
        (Robot(BASE_A, _position_a, PLACEMENT_A, RADIUS),
         Robot(BASE_B, _position_b, PLACEMENT_B, RADIUS)),
        KeepApart(BASE_A, BASE_B, clearance), sample_step,
        params={"icreate": params_json(params),
                "wait": "certified_wait" if wait is None else wait})


def mutant_system(params: ICreateParams = DEFAULT_PARAMS) -> CertifiableSystem:
    """The coordinator that does not wait (``wait = 0``)."""
    return pair_system(params, wait=Q(0))
