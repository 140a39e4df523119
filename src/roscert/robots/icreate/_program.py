"""The go-to-point robot program (spec §2.4, ``examples/icreateMoveToLoc/spec.v``
``robotPureProgam``) and its software agents, topics ``VELOCITY`` and ``TARGETPOS`` (§2.3).

The program is generic over the number type (design §6): with :data:`~roscert.reals.REALS` it
computes on exact computable reals and returns exact rationals (the ``(ℚ × Polar2D ℚ)`` list the
Coq function returns); with a :class:`~roscert.reals.BallField` it runs on arb balls (a box of
targets at once) and returns balls containing every possible delay, raising
:class:`~roscert.reals.BranchUndecided` where the box straddles the branch on the sign of ``Y``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert.agents import PureHandler, SoftwareAgent
from roscert.errors import InputError
from roscert.geometry import Cart2D, Polar2D, polar_theta, polar_theta_sign
from roscert.loe import Message, Topic, mk_delayed_mesg
from roscert.reals import REALS, Field, tapprox
from roscert.robots.icreate._params import ICreateParams

Q = Fraction

VELOCITY = Topic("VELOCITY", Polar2D)
"""ROSCoq ``VELOCITY``: payload ``Polar2D ℚ`` — ``rad`` = linear velocity (m/s), ``theta`` =
angular velocity (rad/s). Published by ``SWNODE``, subscribed by ``MOVABLEBASE``."""

TARGETPOS = Topic("TARGETPOS", Cart2D)
"""ROSCoq ``TARGETPOS``: payload ``Cart2D ℚ`` — the target (metres) relative to the robot's
initial pose. Published by ``EXTERNALCMD``, subscribed by ``SWNODE``."""

Command = tuple[Any, Polar2D[Any]]
"""One output of the program: ``(delay, velocity command)`` — the delay (seconds) is ROSCoq's
message ``Header``: how long after the previous output (or the end of processing) to send."""


def robot_pure_program(target: Cart2D[Any], params: ICreateParams, field: Field[Any] = REALS,
                       delay: Any = None) -> list[Command]:
    """ROSCoq ``robotPureProgam target``: with ``p = Cart2Polar target``,
    ``rotDuration = |θ p| / rotspeed`` and ``translDuration = rad p / linspeed`` output

    1. ``(0, {0, polarθSign(target)·rotspeed})`` — start turning toward the target;
    2. ``(tapprox rotDuration delRes delEps, {0, 0})`` — stop;
    3. ``(delay, {linspeed, 0})`` — start driving;
    4. ``(tapprox translDuration delRes delEps, {0, 0})`` — stop.

    The two durations are computed as ``θ p · (polarθSign/rotspeed)`` (``|polarTheta t| =
    polarTheta t · polarθSign t``, lemma ``polarθSignCorr1``) and ``√(|target|²/linspeed²)``:
    the same reals with fewer operations. ``delay`` overrides ``params.delay`` (the stateful
    variant of §2.6 passes ``|q|``). The target ``(0, 0)`` is allowed here (the program turns by
    π/2 and drives 0, as in Coq); certificates need ``nztp``.
    """
    return _program(target, _constants(params), field, params.delay if delay is None else delay)


def _program(target: Cart2D[Any], k: _Constants, f: Field[Any], d: Any) -> list[Command]:
    """:func:`robot_pure_program` with the parameters' constants ``k`` (the rationals
    ``polarθSign/rotspeed`` and ``1/linspeed²``, the commands) computed once."""
    if polar_theta_sign(target, f) < 0:
        rot_factor, turn = k.rot_factor_neg, k.turn_neg
    else:
        rot_factor, turn = k.rot_factor_pos, k.turn_pos
    x, y = target.x, target.y
    rot = f.mul(polar_theta(target, f), f.const(rot_factor))
    trans = f.sqrt(f.mul(f.add(f.mul(x, x), f.mul(y, y)), f.const(k.inv_linspeed_sq)))
    if f is REALS:
        # the rational simpleApproximate returns (ROSCoq's ℚ delays), without a Real around it
        d1 = tapprox(rot, k.del_res, k.del_eps)
        d3 = tapprox(trans, k.del_res, k.del_eps)
    else:
        d1 = f.tapprox(rot, k.del_res, k.del_eps)
        d3 = f.tapprox(trans, k.del_res, k.del_eps)
    stop = k.stop
    return [(_ZERO, turn), (d1, stop), (d, k.drive), (d3, stop)]


_ZERO = Fraction(0)


class _Constants:
    """What :func:`robot_pure_program` needs of one :class:`ICreateParams`, computed once
    (:func:`_constants`): the exact factors ``±1/rotspeed`` and ``1/linspeed²``, and the
    immutable (hence shared) velocity commands turn (±), stop and drive."""

    __slots__ = ("del_res", "del_eps", "rot_factor_pos", "rot_factor_neg", "inv_linspeed_sq",
                 "turn_pos", "turn_neg", "stop", "drive")

    def __init__(self, p: ICreateParams) -> None:
        self.del_res = p.del_res
        self.del_eps = p.del_eps  # one object, passed on every call: its precision is cached
        self.rot_factor_pos = 1 / p.rotspeed
        self.rot_factor_neg = -1 / p.rotspeed
        self.inv_linspeed_sq = 1 / (p.linspeed * p.linspeed)
        self.turn_pos = Polar2D(_ZERO, p.rotspeed)
        self.turn_neg = Polar2D(_ZERO, -p.rotspeed)
        self.stop = Polar2D(_ZERO, _ZERO)
        self.drive = Polar2D(p.linspeed, _ZERO)


def _constants(p: ICreateParams) -> _Constants:
    """The constants of ``p``, cached by identity (hashing a parameter set's Fractions would cost
    more than the lookup saves; the entry keeps ``p`` alive, so its id is not reused)."""
    entry = _CONSTANTS.get(id(p))
    if entry is not None and entry[0] is p:
        return entry[1]
    k = _Constants(p)
    if len(_CONSTANTS) >= 64:
        _CONSTANTS.clear()
    _CONSTANTS[id(p)] = (p, k)
    return k


_CONSTANTS: dict[int, tuple[ICreateParams, _Constants]] = {}


def _target_payload(payload: Any) -> Cart2D[Fraction]:
    if not isinstance(payload, Cart2D):
        raise InputError(f"TARGETPOS payload must be a Cart2D, got {type(payload).__name__}",
                         field="TARGETPOS", allowed="Cart2D of exact rationals (metres)")
    x, y = payload.x, payload.y
    if type(x) is Fraction and type(y) is Fraction:
        return payload
    for name, v in (("x", x), ("y", y)):
        if isinstance(v, bool) or not isinstance(v, (int, Fraction)):
            raise InputError(f"TARGETPOS.{name} must be an exact rational, got {v!r}",
                             field=f"TARGETPOS.{name}", allowed="int or Fraction (metres)")
    return Cart2D(Q(x), Q(y))


@dataclass(frozen=True)
class GoToPoint:
    """``robotPureProgam`` for fixed parameters, as the payload function of a pure handler
    (``delayedLift2Mesg``): ``Cart2D`` target → ``[(delay, Polar2D command)]``."""

    params: ICreateParams

    def __call__(self, target: Cart2D[Any]) -> list[Command]:
        p = self.params
        return _program(_target_payload(target), _constants(p), REALS, p.delay)


def controller_handler(params: ICreateParams) -> PureHandler:
    """ROSCoq ``mkPureProcess (delayedLift2Mesg robotPureProgam)``: reads ``TARGETPOS``, writes
    ``VELOCITY``."""
    return PureHandler(TARGETPOS, VELOCITY, GoToPoint(params))


def controller(params: ICreateParams) -> SoftwareAgent[None]:
    """ROSCoq ``ControllerNode`` at ``SWNODE``: the pure handler with ``(procTime, sendTimeAcc)``
    (``SwSemantics``)."""
    return SoftwareAgent(controller_handler(params), None, (TARGETPOS,), (VELOCITY,),
                         params.proc_time, params.send_time_acc)


@dataclass(frozen=True)
class DoublingDelayHandler:
    """The deployed process of ``icreateConcrete.v`` (spec §2.6, ``SwProcessInstance``): state
    ``q : ℚ`` (initially 1); on each target it runs ``robotPureProgam`` with ``delay = |q|`` and
    sets the state to ``2q`` — successive targets use delays 1, 2, 4, … s."""

    params: ICreateParams

    def handle(self, state: Fraction, msg: Message) -> tuple[Fraction, list[Message]]:
        payload = msg.payload_on(TARGETPOS)
        if payload is None:
            return state, []
        cmds = robot_pure_program(_target_payload(payload), self.params, delay=abs(state))
        return 2 * state, [mk_delayed_mesg(VELOCITY, c, d) for d, c in cmds]


def doubling_controller(params: ICreateParams) -> SoftwareAgent[Fraction]:
    """The stateful controller of spec §2.6 as a software agent (initial state 1)."""
    return SoftwareAgent(DoublingDelayHandler(params), Q(1), (TARGETPOS,), (VELOCITY,),
                         params.proc_time, params.send_time_acc)
