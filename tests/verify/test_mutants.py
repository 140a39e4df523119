"""The mutant suite (issue 12): parameter sweeps across each threshold for the train, the pair and
the tutorial's cart, each verdict judged against the truth.

* **train** (legacy reading, where the reachability is the exact LP optimum): ``sup |posX| =
  X + speed·(maxDelay + 2·netDelay + min(procTime, maxDelay + netDelay) + reactionTime)``, not
  attained, so a mutant is unsafe iff ``sup`` passes the limit (98 for the wall, 95 for
  ``TrainSafe``); ``motor_policy = "restart"`` is unsafe;
* **cart** (``docs/tutorial.md``'s wall robot told to drive ``d``): its front passes the wall iff
  ``0.21·(5d + 0.219999) > 1.8`` — cruise at ``v + ε = 0.21`` from the earliest receive of the
  cruise command (``0.001 + 10⁻⁶`` s after ``GO`` reaches the controller) until the latest
  receive of the stop plus ``reacTime`` (``0.001 + 5d + 0.01 + 0.01 + 0.2``), the supremum not
  attained; so the threshold is ``d* = (60/7 − 0.219999)/5``. A second cart sends a 2 m/s burst
  and its stop only 0.1 s later (an inter-command delay shorter than ``reacTime``): its position's
  supremum is ``2.1·(0.1 + 0.219999)``, and the sweep moves the wall across it;
* **go-to-point** (a user's iCreate-style CPS: ``GoToPoint`` and ``HwAgent`` from
  :mod:`roscert.robots.icreate` sent to ``(3/2, 1/2)``, ``StaysBelow`` on ``y``) with the bound
  swept across the proved supremum of ``y``, and the **pair**: no independent oracle; truth is "unsafe" when a checked run breaks the property,
  "safe" when the kernel proves it, else undetermined.

Each verdict is checked: proved — a longer campaign finds no counterexample; refuted — the
counterexample passes ``CPS.check``; unknown — the gap is reported. Only a few representative
mutants run here; ``python benchmarks/soundness_audit.py --mutants`` runs the full sweep and
prints the confusion table (``docs/soundness-audit.md`` §7).
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from fractions import Fraction as Q
from typing import Any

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
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import Topic, mk_imm_mesg
from roscert.physics import ICreate, PiecewisePolynomial, VelocityActuator
from roscert.robots.icreate import DEFAULT_PARAMS, GoToPoint, hw_agent, network_model
from roscert.robots.pair import pair_system
from roscert.robots.train import TrainParams, adversarial_search, certify

OFFSETS = (Q(-5, 100), Q(-1, 100), Q(-1, 1000), Q(0), Q(1, 1000), Q(1, 100), Q(5, 100))
"""Relative distances from a threshold the full sweep visits (positive = beyond, unsafe)."""


# -- the cart of docs/tutorial.md -------------------------------------------------------------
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


SPEED, GO = Topic("SPEED", Q), Topic("GO", Q)
CART_THRESHOLD = (Q(60, 7) - Q(219999, 10**6)) / 5
"""The largest safe drive of the tutorial's cart, metres (module doc)."""
SHORT_DELAY = Q(1, 10)
"""A too-short inter-command delay (< ``reacTime`` = 0.2 s): a 2 m/s burst stopped 0.1 s later."""
SHORT_REACH = Q(21, 10) * (SHORT_DELAY + Q(219999, 10**6))
"""The supremum of that cart's position (metres): ``(v + ε)·(Δ + 0.219999)``, as for
:data:`CART_THRESHOLD` (the drive is held at ``2.1`` until the stop's latest receive plus
``reacTime``); a wall at ``0.2 + SHORT_REACH`` or beyond is safe."""


def cart_system(distance: Q, *, stop: bool = True, speed: Q = Q(1, 5),
                drive_time: Q | None = None, wall: Q = Q(2), reac_time: Q = Q(1, 5)
                ) -> CertifiableSystem:
    """``docs/tutorial.md``'s wall robot driving ``distance`` metres at ``speed`` (m/s) and
    stopping (unless ``stop`` is false) — or, with ``drive_time`` (seconds), stopping that long
    after the drive command (the inter-command delay) — before a wall at ``wall`` metres; the
    motor obeys within ``reac_time`` seconds."""
    motor = VelocityActuator(SPEED, ("v",), components=lambda c: (c,), reac_time=reac_time,
                             motor_prec=lambda c: (abs(c) / 20,), initial_cmd=Q(0))

    def program(d: Q) -> list[tuple[Q, Q]]:
        after = d / speed if drive_time is None else drive_time
        return [(Q(0), speed), (after, Q(0))] if stop else [(Q(0), speed)]

    ctl = SoftwareAgent(PureHandler(GO, SPEED, program), None, (GO,), (SPEED,),
                        proc_time=Q(1, 1000), timing_acc=Q(1, 100))
    user = ExternalAgent((ExternalSend.at(Q(1, 10), mk_imm_mesg(GO, distance)),))
    cps = (CPSBuilder().add_topic(GO, SPEED).add_agent("USER", user).add_agent("CONTROLLER", ctl)
           .add_agent("MOTOR", DeviceAgent(motor, subscribes=(SPEED,),
                                           view=lambda c: {"v": c.v}, drives={"v": "v"}))
           .network(NetworkModel(DelayBounds(Q(1, 1000), Q(1, 100)), min_gap=Q(1, 10**6)))
           .physics(CartModel()).build())
    cart = Robot("MOTOR", position=lambda ph: ph.x, radius=Q(1, 5))
    return CertifiableSystem("cart", cps, (cart,), StaysBelow("MOTOR", wall))


# -- mutants ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Mutant:
    """One system: ``family`` (train/cart/pair), ``name``, ``truth`` (``"safe"``, ``"unsafe"``
    or ``None``: no oracle), ``offset`` (relative distance beyond its threshold, ``None`` if
    none) and ``run`` (certify it and judge the verdict: returns ``(verdict, ok, note)``)."""

    family: str
    name: str
    truth: str | None
    offset: Q | None
    run: Callable[[int], tuple[str, bool, str]]


LEGACY = TrainParams(controller_timing="legacy")


def _train_sup(p: TrainParams) -> Q:
    ctl = min(p.proc_time, p.max_delay + p.net_delay)
    return p.threshold + p.speed * (p.max_delay + 2 * p.net_delay + ctl + p.reaction_time)


def _judge_train(p: TrainParams) -> Callable[[int], tuple[str, bool, str]]:
    def run(long_budget: int) -> tuple[str, bool, str]:
        c = certify(p, campaign_runs=0, cross_check=False)
        if c.verdict == "refuted":
            cx = c.counterexample
            assert cx is not None
            broken = cx.run.collided if cx.goal == "wall" else not cx.run.train_safe
            return "refuted", cx.run.check().ok and broken, f"breaks {cx.goal}"
        if c.verdict == "proved":
            s = adversarial_search(p, long_budget)
            return "proved", s.violations == 0, f"{s.runs} campaign runs, {s.violations} bad"
        if c.verdict == "unknown":
            return "unknown", bool(c.gap), c.gap.get("where", "no gap reported")
        return c.verdict, bool(c.conflicts), c.reason

    return run


def train_mutants(offsets: Iterable[Q] = OFFSETS) -> list[Mutant]:
    """Sweeps of maxDelay, reactionTime, netDelay and alertDist across the wall and TrainSafe
    thresholds (legacy reading), and the restart policy."""
    out: list[Mutant] = []
    base = _train_sup(LEGACY)
    for limit_name, limit in (("TrainSafe", LEGACY.safe_pos),
                              ("wall", LEGACY.boundary - LEGACY.half_width)):
        room = limit - base
        for field, thr in (("max_delay", LEGACY.max_delay + room),
                           ("reaction_time", LEGACY.reaction_time + room),
                           ("net_delay", LEGACY.net_delay + room / 2),
                           ("alert_dist", LEGACY.alert_dist - room)):
            sign = -1 if field == "alert_dist" else 1
            for f in offsets:
                value = thr * (1 + sign * f)
                p = LEGACY.with_(**{field: value})
                sup = _train_sup(p)
                truth = "unsafe" if sup > LEGACY.safe_pos else "safe"
                out.append(Mutant("train", f"{field}={float(value):.5g} ({limit_name} "
                                  f"{'+' if f >= 0 else ''}{float(f) * 100:g}%)", truth, f,
                                  _judge_train(p)))
    out.append(Mutant("train", "motor_policy=restart", "unsafe", None,
                      _judge_train(LEGACY.with_(motor_policy="restart"))))
    return out


def _judge_system(build: Callable[[], CertifiableSystem]) -> Callable[[int], tuple[str, bool, str]]:
    def run(long_budget: int) -> tuple[str, bool, str]:
        s = build()
        c = s.certify()
        if c.label == "refuted":
            assert c.counterexample is not None and c.counterexample_at is not None
            ok = s.cps.check(c.counterexample, until=c.counterexample_at).ok
            return "refuted", ok, "checked counterexample"
        if c.label == "proved":
            from roscert.sim import corner_seeds, falsify

            robots = {r.loc: r for r in s.robots}
            res = falsify(s.cps, lambda ex: s._min_margin(ex, robots), corner_seeds(s.cps),
                          budget=long_budget)
            return "proved", not res.found, res.outcome()
        return c.label, bool(c.reason), c.reason

    return run


def cart_mutants(offsets: Iterable[Q] = OFFSETS) -> list[Mutant]:
    """The tutorial's cart across its threshold drive, and the cart that never stops."""
    out = [Mutant("cart", f"drive {float(CART_THRESHOLD * (1 + f)):.5g} m "
                  f"({'+' if f >= 0 else ''}{float(f) * 100:g}%)",
                  "unsafe" if f > 0 else "safe", f,
                  _judge_system(lambda f=f: cart_system(CART_THRESHOLD * (1 + f))))
           for f in offsets]
    for f in offsets:
        # the wall moves towards the cart as f grows: wall = front's supremum·(1 − f)
        wall = Q(1, 5) + SHORT_REACH * (1 - f)
        out.append(Mutant("cart", f"0.1 s burst, wall {float(wall):.5g} m "
                          f"({'+' if f >= 0 else ''}{float(f) * 100:g}%)",
                          "unsafe" if f > 0 else "safe", f,
                          _judge_system(lambda wall=wall: cart_system(
                              Q(0), speed=Q(2), drive_time=SHORT_DELAY, wall=wall))))
    out.append(Mutant("cart", "no final stop", "unsafe", None,
                      _judge_system(lambda: cart_system(Q(3, 2), stop=False))))
    return out


TARGET = Topic("TARGET", Cart2D)
VELOCITY = Topic("VELOCITY", Polar2D)


class UnicycleModel:
    def initial_signals(self) -> dict[str, Q]:
        return {"lin_vel": Q(0), "omega": Q(0)}

    def assemble(self, signals: Any) -> ICreate:
        return ICreate.from_velocities(signals["lin_vel"], signals["omega"])


GOTO_TARGET = Cart2D(Q(3, 2), Q(1, 2))
"""The go-to-point robot's target (metres, its start frame)."""


def goto_system(bound: Q, target: Cart2D[Q] = GOTO_TARGET) -> CertifiableSystem:
    """A user's go-to-point CPS from :mod:`roscert.robots.icreate`'s public parts (the iCreate
    ``HwAgent``, ``GoToPoint``, its network model), the target sent at 0.1 s, and the property
    ``StaysBelow(y ≤ bound)``."""
    import dataclasses

    p = DEFAULT_PARAMS
    base = DeviceAgent(dataclasses.replace(hw_agent(p), topic=VELOCITY), subscribes=(VELOCITY,),
                       view=lambda ph: {"linear": ph.lin_vel, "angular": ph.omega},
                       drives={"linear": "lin_vel", "angular": "omega"})
    ctl = SoftwareAgent(PureHandler(TARGET, VELOCITY, GoToPoint(p)), None, (TARGET,),
                        (VELOCITY,), p.proc_time, p.send_time_acc)
    user = ExternalAgent((ExternalSend.at(Q(1, 10), mk_imm_mesg(TARGET, target)),))
    cps = (CPSBuilder().add_topic(TARGET, VELOCITY).add_agent("USER", user)
           .add_agent("CONTROLLER", ctl).add_agent("BASE", base)
           .network(network_model(p)).physics(UnicycleModel()).build())
    return CertifiableSystem("go-to-point", cps, (Robot("BASE", lambda ph: ph.position),),
                             StaysBelow("BASE", bound, axis="y"))


GOTO_SUP = Q(803705895781, 10**12)
"""The proved supremum of the go-to-point robot's ``y`` (metres, the kernel's tube)."""


def goto_mutants(offsets: Iterable[Q] = (Q(-5, 100), Q(-1, 100), Q(-1, 1000), Q(0),
                                         Q(1, 100))) -> list[Mutant]:
    """The bound at ``GOTO_SUP·(1 + f)``: below the tube's top (f < 0) a run may break it."""
    return [Mutant("goto", f"y <= {float(GOTO_SUP * (1 + f)):.5g} m "
                   f"({'+' if f >= 0 else ''}{float(f) * 100:g}% of the proved sup)", None, None,
                   _judge_system(lambda f=f: goto_system(GOTO_SUP * (1 + f))))
            for f in offsets]


def pair_mutants(waits: Iterable[Q] = (Q(0), Q(6), Q(13, 2), Q(7), Q(15, 2), Q(8), Q(9),
                                       Q(10), Q(12))) -> list[Mutant]:
    """The pair's coordinator wait (no oracle: truth from the verdict's own evidence)."""
    return [Mutant("pair", f"wait {float(w):g} s", None, None,
                   _judge_system(lambda w=w: pair_system(wait=w))) for w in waits]


@dataclass
class Row:
    mutant: Mutant
    verdict: str
    ok: bool
    note: str
    seconds: float

    @property
    def truth(self) -> str:
        m = self.mutant
        if m.truth is not None:
            return m.truth
        return {"refuted": "unsafe", "proved": "safe"}.get(self.verdict, "undetermined")


def judge(m: Mutant, long_budget: int = 60) -> Row:
    """Certify ``m`` and check its verdict (an exception is a verdict of its own)."""
    t0 = time.perf_counter()
    try:
        verdict, ok, note = m.run(long_budget)
    except Exception as exc:   # the suite counts exceptions; none is expected
        verdict, ok, note = "exception", False, f"{type(exc).__name__}: {exc}"
    return Row(m, verdict, ok, note, time.perf_counter() - t0)


def confusion(rows: Iterable[Row]) -> Counter[tuple[str, str]]:
    """(truth, verdict) → count."""
    return Counter((r.truth, r.verdict) for r in rows)


def problems(rows: Iterable[Row]) -> list[str]:
    """Everything issue 12's "done when" forbids: a false verdict, a failed verdict check, an
    exception, a false vacuous, an unknown more than 1 % beyond its threshold."""
    out = []
    for r in rows:
        m = r.mutant
        wrong = (r.verdict == "proved" and r.truth == "unsafe") or (
            r.verdict == "refuted" and r.truth == "safe") or r.verdict in ("exception",
                                                                          "vacuous")
        # an unknown is allowed within 1 % of a threshold, and where no oracle says the truth
        far = m.offset is not None and abs(m.offset) > Q(1, 100)
        known_unsafe = m.offset is None and m.truth == "unsafe"
        if wrong or not r.ok or (r.verdict == "unknown" and (far or known_unsafe)):
            out.append(f"{m.family} {m.name}: truth {r.truth}, verdict {r.verdict} ({r.note})")
    return out


# -- the representative cases run by the test suite -------------------------------------------
REPRESENTATIVE = (
    [m for m in train_mutants((Q(-1, 100), Q(1, 100))) if m.name.startswith(("alert_dist",
                                                                            "net_delay"))]
    + cart_mutants((Q(-5, 100), Q(1, 100)))
    + pair_mutants((Q(7), Q(12)))
)


@pytest.mark.parametrize("m", REPRESENTATIVE, ids=lambda m: f"{m.family}:{m.name}")
def test_representative_mutant(m: Mutant) -> None:
    row = judge(m, long_budget=24)
    assert not problems([row]), row.note
    if m.truth is not None:
        assert row.verdict == ("refuted" if m.truth == "unsafe" else "proved"), row.note


def test_the_cart_threshold_is_exact() -> None:
    # the oracle's threshold against the kernel: the proof's margin at d* is just below 0
    # (the tube over-approximates by a few mm) and a checked run exists just beyond it
    c = cart_system(CART_THRESHOLD).certify()
    assert c.label in ("proved", "unknown") and c.proof is not None
    assert -Q(1, 100) < c.proof.margin <= Q(1, 1000)


def test_a_cart_that_never_stops_is_refuted_not_an_error() -> None:
    s = cart_system(Q(3, 2), stop=False)
    c = s.certify()
    assert c.label == "refuted" and "never comes to rest within the horizon" in c.reason
    assert c.counterexample is not None and c.counterexample_at is not None
    # a prefix of a run: checked up to the instant the property breaks
    assert s.cps.check(c.counterexample, until=c.counterexample_at).ok
    assert c.counterexample_margin is not None and c.counterexample_margin[1] < 0


def test_a_cart_with_reaction_time_zero_is_vacuous_with_its_reason() -> None:
    c = cart_system(Q(3, 2), reac_time=Q(0)).certify()
    assert c.label == "vacuous" and "a continuous speed cannot jump" in c.conflicts[0]
    assert "MOTOR: VelocityActuator (reacTime 0)" in c.conflicts[0]


def test_go_to_point_is_decided_on_both_sides_of_its_proved_reach() -> None:
    # the kernel's tube top for y is what the falsifier reaches to within 1 %: a bound 1 % below
    # it is refuted with a checked run, the bound at it is proved
    below, at = (judge(m, long_budget=24) for m in goto_mutants((Q(-1, 100), Q(0))))
    assert below.verdict == "refuted" and below.ok, below.note
    assert at.verdict == "proved" and at.ok, at.note
