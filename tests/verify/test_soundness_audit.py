"""Independent soundness attack on the verifier's kernel (``docs/soundness-audit.md``).

Nothing of ``roscert.verify`` is reused to *generate* or *judge* a behaviour: the spec (ROSCoq
§1.1 ``changesTo``, §1.6 ``SwSemantics``, §1.7 ``accDelDelay`` + FIFO, §2.2 ``HwAgent``) is restated
here from the reference, an execution is built from a strategy vector (timing corners or odd
instants per message, piecewise-constant bang-bang velocities on the extremes of ``changesTo``,
switching at arbitrary rationals inside reaction windows), re-checked against that restated spec
(:func:`admissible`), integrated in closed form for piecewise-constant ``v``, ``ω`` with exact
rational headings and arb balls for the positions, and compared with the kernel's boxes. Only the
robot program (``robot_pure_program``: it *is* the thing certified) and ``motorPrec`` (a parameter)
come from roscert.

Why piecewise-constant signals are enough: ``HwAgent`` speaks of continuous velocities, but every
signal built here is the L¹ limit of continuous admissible ones (each jump replaced by a ramp of
width 1/n placed so that it stays inside the convex set the spec allows at that moment, and a
dwell of 1/n at each receive so the literal reading of ``changesTo`` clause (ii) is met too); the
poses converge, and the proved boxes are closed, so a pose *certainly outside* a box (its arb ball
misses the box) would be a genuine counterexample.

The search (:func:`attack`): for each instant (``mt1``–``mt3``, ``rest``), coordinate (x, y, θ,
X', Y', φ) and direction, start from structured bang-bang seeds and hill-climb (coordinate sweeps
over {0, 1} and random rationals with large odd denominators). The fast cases below run in CI;
``benchmarks/soundness_audit.py`` runs the long campaign over random admissible parameter sets.
"""

from __future__ import annotations

import copy
import random
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from flint import arb, ctx, fmpq
from verify_cart import WIDE, cart_cps

import roscert
from roscert.agents import QInterval
from roscert.errors import AssumptionError, InputError, SpecError, VerificationError
from roscert.geometry import Cart2D
from roscert.robots.icreate import (
    DEFAULT_PARAMS,
    AffineMotorPrec,
    ICreateParams,
    certify_region,
    certify_target,
    robot_pure_program,
    schedule_for,
)
from roscert.verify import (
    Placement,
    Proved,
    UnicycleSchedule,
    VelocityCommand,
    prove_reach,
    prove_sweep,
    receive_intervals,
    separation_bound,
)

Q = Fraction
R = fmpq                 # the attack's exact rationals (flint's, ~10x faster than Fraction)
INSTANTS = ("mt1", "mt2", "mt3", "rest")
COORDS = ("x", "y", "theta", "xp", "yp", "phi")
CHANNELS = ("lin", "ang")
PHASE_KNOBS = 7          # per phase and channel: tr, trans a/b/switch, band a/b/switch
ZERO, ONE = R(0), R(1)


def _r(q: Fraction | int) -> fmpq:
    q = Q(q)
    return R(q.numerator, q.denominator)


# ---------------------------------------------------------------------------------------------
# The spec, restated (spec §1.1, §1.6, §1.7, §2.2-§2.3)


@dataclass(frozen=True)
class Command:
    """One program output: header delay ``d`` (s), targets ``v`` (m/s), ``w`` (rad/s) and
    ``motorPrec`` of the command ``ev``, ``ew``."""

    d: fmpq
    v: fmpq
    w: fmpq
    ev: fmpq
    ew: fmpq


@dataclass(frozen=True)
class Spec:
    """What an execution of ``icreateMoveToLoc`` for one target must satisfy."""

    target: tuple[fmpq, fmpq]
    commands: tuple[Command, ...]
    reac: fmpq            # reacTime
    proc: fmpq            # procTime
    acc: fmpq             # sendTimeAcc
    deliv_lo: fmpq        # expectedDelivDelay − delivDelayVar (may be ≤ 0)
    deliv_hi: fmpq        # expectedDelivDelay + delivDelayVar
    gap: fmpq             # minGap: events at one location at least this far apart
    windows: tuple[tuple[fmpq, fmpq], ...] | None = None
    """Generic schedules (no software agent): receive ``k`` anywhere in ``windows[k]``, in
    order; the send/delivery fields are then unused."""


def icreate_spec(target: tuple[Fraction, Fraction], p: ICreateParams) -> Spec:
    cmds = []
    for d, c in robot_pure_program(Cart2D(target[0], target[1]), p):
        prec = p.motor_prec(c)
        cmds.append(Command(_r(d), _r(c.rad), _r(c.theta), _r(prec.rad), _r(prec.theta)))
    return Spec((_r(target[0]), _r(target[1])), tuple(cmds), _r(p.reac_time), _r(p.proc_time),
                _r(p.send_time_acc), _r(p.expected_deliv_delay - p.deliv_delay_var),
                _r(p.expected_deliv_delay + p.deliv_delay_var), _r(p.min_gap))


Signal = list[tuple[fmpq, fmpq]]
"""Piecewise constant: ``[(t_i, value_i)]``, value_i on ``[t_i, t_{i+1})``, the last forever."""


@dataclass
class Execution:
    t0: fmpq                       # SWNODE's receipt of the target
    sends: list[fmpq]
    receives: list[fmpq]           # mt0 … mt3
    signals: dict[str, Signal]


def _value_before(sig: Signal, t: fmpq) -> fmpq:
    """The left limit ``f(t⁻)`` (= ``f(t)`` of the continuous approximants)."""
    val = sig[0][1]
    for s, v in sig:
        if s >= t:
            break
        val = v
    return val


def admissible(spec: Spec, ex: Execution) -> list[str]:
    """The ways ``ex`` breaks the restated spec (empty: admissible)."""
    bad: list[str] = []
    n = len(spec.commands)
    total = ZERO
    prev_s, prev_r = ex.t0, None
    for k, c in enumerate(spec.commands):
        total += c.d
        s, r = ex.sends[k], ex.receives[k]
        if spec.windows is not None:
            lo, hi = spec.windows[k]
            if not lo <= r - ex.t0 <= hi:
                bad.append(f"receive {k} outside its window")
            if prev_r is not None and r - prev_r < spec.gap:
                bad.append(f"receive {k} not after receive {k - 1}")
            prev_r = r
            continue
        if abs(s - (ex.t0 + spec.proc + total)) > spec.acc:
            bad.append(f"send {k} outside sendTimeAcc")
        if s - prev_s < spec.gap:
            bad.append(f"send {k} not after the previous SWNODE event by minGap")
        delta = r - s
        if not (spec.deliv_lo <= delta <= spec.deliv_hi and delta > 0):
            bad.append(f"delivery {k} delay {delta} outside accDelDelay")
        if prev_r is not None and r - prev_r < spec.gap:
            bad.append(f"receive {k} not after receive {k - 1} by minGap (FIFO, timeDistinct)")
        prev_s, prev_r = s, r
    for ch in CHANNELS:
        sig = ex.signals[ch]
        if sig[0] != (ZERO, ZERO):
            bad.append(f"{ch}: does not start at rest")
        for s, v in sig:
            if s < ex.receives[0] and v != 0:
                bad.append(f"{ch}: moves before mt0 (initialVel, motorPrec0)")
        for k, c in enumerate(spec.commands):
            target, eps = (c.v, c.ev) if ch == "lin" else (c.w, c.ew)
            tm = ex.receives[k]
            end = ex.receives[k + 1] if k + 1 < n else None
            f0 = _value_before(sig, tm)
            lo_t, hi_t = min(f0, target - eps), max(f0, target + eps)
            # the pieces of this phase, in order: (start, value)
            pieces: list[tuple[fmpq, fmpq]] = []
            for i, (s, v) in enumerate(sig):
                nxt = sig[i + 1][0] if i + 1 < len(sig) else None
                a = max(s, tm)
                b = nxt if end is None else (end if nxt is None else min(nxt, end))
                if (b is not None and b <= a) or (end is not None and a >= end):
                    continue
                pieces.append((a, v))
            # tr* = start of the final in-band run (the end of the phase if there is none)
            tr: fmpq | None = end
            for a, v in reversed(pieces):
                if abs(v - target) <= eps:
                    tr = a
                else:
                    break
            if tr is None or tr > tm + spec.reac:
                bad.append(f"{ch}: command {k} not obeyed within reacTime")
                continue
            for a, v in pieces:
                if a < tr and not lo_t <= v <= hi_t:
                    bad.append(f"{ch}: command {k} transition leaves between(f(tm), v, eps)")
    return bad


# ---------------------------------------------------------------------------------------------
# Executions from strategy vectors


def n_knobs(spec: Spec) -> int:
    n = len(spec.commands)
    return 1 + 2 * n + len(CHANNELS) * PHASE_KNOBS * n


def realise(spec: Spec, u: Sequence[fmpq]) -> Execution | None:
    """The execution chosen by ``u`` (knobs in [0, 1]), or ``None`` if the timing it asks for
    breaks an ordering constraint that cannot be repaired inside the windows."""
    n = len(spec.commands)
    t0 = 3 * u[0]                      # T0 is arbitrary: shift invariance is part of the claim
    sends: list[fmpq] = []
    recvs: list[fmpq] = []
    total = ZERO
    d_lo = max(spec.deliv_lo, spec.gap)
    if d_lo > spec.deliv_hi:
        return None
    for k, c in enumerate(spec.commands):
        if spec.windows is not None:
            lo, hi = spec.windows[k]
            r = t0 + lo + (hi - lo) * u[1 + 2 * k]
            if recvs:
                r = max(r, recvs[-1] + spec.gap)
            if r > t0 + hi:
                return None
            sends.append(r)
            recvs.append(r)
            continue
        total += c.d
        nominal = t0 + spec.proc + total
        s = nominal - spec.acc + 2 * spec.acc * u[1 + 2 * k]
        s = max(s, (sends[-1] if sends else t0) + spec.gap)
        if s > nominal + spec.acc:
            return None
        r = s + d_lo + (spec.deliv_hi - d_lo) * u[2 + 2 * k]
        if recvs:
            r = max(r, recvs[-1] + spec.gap)
        if r - s > spec.deliv_hi:
            return None
        sends.append(s)
        recvs.append(r)
    signals: dict[str, Signal] = {}
    for ci, ch in enumerate(CHANNELS):
        sig: Signal = [(ZERO, ZERO)]

        def put(a: fmpq, b: fmpq, v: fmpq, sig: Signal = sig) -> None:
            if b > a:                      # only pieces of positive length
                if sig[-1][1] != v:
                    sig.append((a, v))

        for k, c in enumerate(spec.commands):
            target, eps = (c.v, c.ev) if ch == "lin" else (c.w, c.ew)
            tm = recvs[k]
            end = recvs[k + 1] if k + 1 < n else None
            f0 = sig[-1][1]                # the left limit f(tm⁻)
            lo_t, hi_t = min(f0, target - eps), max(f0, target + eps)
            base = 1 + 2 * n + (k * len(CHANNELS) + ci) * PHASE_KNOBS
            k_tr, ta, tb, ts, ba, bb, bs = u[base:base + PHASE_KNOBS]
            tr = tm + spec.reac * k_tr
            t_end = tr if end is None else min(tr, end)
            sw = tm + (t_end - tm) * ts
            put(tm, sw, lo_t + (hi_t - lo_t) * ta)
            put(sw, t_end, lo_t + (hi_t - lo_t) * tb)
            if end is None or tr < end:
                b_end = tr + 1 if end is None else end
                sw = tr + (b_end - tr) * bs
                put(tr, sw, target - eps + 2 * eps * ba)
                put(sw, b_end, target - eps + 2 * eps * bb)
                if end is None and sig[-1][1] != target - eps + 2 * eps * bb:
                    sig.append((b_end, target - eps + 2 * eps * bb))
        signals[ch] = sig
    return Execution(t0, sends, recvs, signals)


def _rat(x: arb) -> fmpq:
    """The (exact, dyadic) midpoint of a ball as a rational."""
    m, e = x.mid().man_exp()
    mi, ei = int(m), int(e)
    return R(mi * 2**ei) if ei >= 0 else R(mi, 2**-ei)


@dataclass(frozen=True)
class Steer:
    """Drive the linear velocity to push ``sign · ∫ v·cos(θ − gamma)`` up (the derivative of x,
    y, X' or Y' for ``gamma`` = 0, π/2, α, α + π/2)."""

    gamma: arb
    sign: int


def steer_linear(spec: Spec, ex: Execution, steer: Steer) -> Signal:
    """The linear velocity that maximises the steered integral for the heading of ``ex``
    point-wise: in each phase the extreme of ``between(f(tm), v, ε)`` until ``tm + reacTime``
    (the transition set contains the band, so reacting late is never worse), then the extreme
    of the band, switching sign at every zero of ``cos(θ(s) − gamma)`` (computed in arb and
    rounded to a rational instant: any instant is admissible, only optimality is approximate)."""
    ang = ex.signals["ang"]
    # heading at the breakpoints of the angular velocity; zero crossings of the steered cosine
    cuts: set[fmpq] = set(ex.receives)
    th = ZERO
    pi = arb.pi()
    for i, (a, w) in enumerate(ang):
        b = ang[i + 1][0] if i + 1 < len(ang) else None
        if b is None:
            break
        if w != 0:
            th_b = th + w * (b - a)
            lo, hi = (th, th_b) if w > 0 else (th_b, th)
            # θ = gamma + π/2 + kπ
            k0 = int(((arb(lo) - steer.gamma - pi / 2) / pi).floor().mid().man_exp()[0]) - 1
            k1 = int(((arb(hi) - steer.gamma - pi / 2) / pi).floor().mid().man_exp()[0]) + 2
            for k in range(k0, k1 + 1):
                s = arb(a) + (steer.gamma + pi / 2 + k * pi - arb(th)) / arb(w)
                if arb(a) < s < arb(b):
                    cuts.add(_rat(s))
        cuts.add(a)
        th = th + w * (b - a)
    n = len(spec.commands)
    sig: Signal = [(ZERO, ZERO)]

    def heading_at(t: fmpq) -> fmpq:
        val, th = ZERO, ZERO
        for i, (a, w) in enumerate(ang):
            b = ang[i + 1][0] if i + 1 < len(ang) else None
            if b is not None and b <= t:
                th += w * (b - a)
                continue
            val = th + w * (t - a)
            break
        return val

    for k, c in enumerate(spec.commands):
        tm = ex.receives[k]
        end = ex.receives[k + 1] if k + 1 < n else tm + spec.reac + 1
        f0 = sig[-1][1]
        trans = (min(f0, c.v - c.ev), max(f0, c.v + c.ev))
        band = (c.v - c.ev, c.v + c.ev)
        tr = min(tm + spec.reac, end)
        pts = sorted({tm, tr, end} | {t for t in cuts if tm < t < end})
        for a, b in zip(pts, pts[1:], strict=False):
            g = steer.sign * (arb(heading_at((a + b) / 2)) - steer.gamma).cos()
            lo, hi = trans if a < tr else band
            v = hi if g > 0 else lo if g < 0 else (lo + hi) / 2
            if sig[-1][1] != v:
                sig.append((a, v))
        if k + 1 == n and sig[-1][1] != c.v:
            sig.append((end, c.v))
    return sig


# ---------------------------------------------------------------------------------------------
# Exact integration (closed form per piece; headings exact rationals, positions arb balls)


def poses(spec: Spec, ex: Execution, prec: int = 96, samples: Sequence[fmpq] = ()
          ) -> dict[str, dict[str, arb]]:
    """The pose at ``mt1``–``mt3`` and at rest in world and target frame (arb balls that
    contain the exact pose of the piecewise-constant execution), and at each absolute time of
    ``samples`` (named ``"s0"``, ``"s1"``, …)."""
    marks = {f"mt{k}": ex.receives[k] for k in range(1, len(ex.receives))}
    marks.update({f"s{i}": t for i, t in enumerate(samples)})
    by_time: dict[fmpq, list[str]] = {}
    for name, t in marks.items():
        by_time.setdefault(t, []).append(name)
    lin, ang = ex.signals["lin"], ex.signals["ang"]
    # after the last breakpoint both signals are constant; the last command is an exact stop
    assert lin[-1][1] == 0 == ang[-1][1], "the execution does not come to rest"
    times = sorted({t for t, _ in lin} | {t for t, _ in ang} | set(by_time))
    out: dict[str, dict[str, arb]] = {}
    with ctx.workprec(prec):
        tx, ty = spec.target
        norm = arb(tx * tx + ty * ty).sqrt()
        ux, uy = arb(tx) / norm, arb(ty) / norm
        alpha = arb.atan2(arb(ty), arb(tx))
        x, y, th = arb(0), arb(0), ZERO
        s_th, c_th = arb(0), arb(1)
        il = ia = 0

        def frame() -> dict[str, arb]:
            return {"x": x, "y": y, "theta": arb(th), "xp": ux * x + uy * y,
                    "yp": ux * y - uy * x, "phi": arb(th) - alpha}

        for i, a in enumerate(times):
            for name in by_time.get(a, ()):
                out[name] = frame()
            if i + 1 == len(times):
                break
            b = times[i + 1]
            while il + 1 < len(lin) and lin[il + 1][0] <= a:
                il += 1
            while ia + 1 < len(ang) and ang[ia + 1][0] <= a:
                ia += 1
            v, w, h = lin[il][1], ang[ia][1], b - a
            th1 = th + w * h
            s1, c1 = arb(th1).sin_cos() if w != 0 else (s_th, c_th)
            if v != 0:
                if w == 0:
                    x, y = x + arb(v * h) * c_th, y + arb(v * h) * s_th
                else:
                    r = arb(v / w)
                    x, y = x + r * (s1 - s_th), y - r * (c1 - c_th)
            th, s_th, c_th = th1, s1, c1
        out["rest"] = frame()
    return out


# ---------------------------------------------------------------------------------------------
# Comparison with the kernel's boxes and the search

Boxes = dict[str, dict[str, tuple[arb, arb]]]


@dataclass
class Extreme:
    """The adversary's best value of one (instant, coordinate, direction)."""

    value: arb
    knobs: list[fmpq]
    steer: Steer | None = None


@dataclass
class AttackResult:
    """Escapes (a pose certainly outside a proved box: an unsoundness) and, per instant and
    coordinate, the adversary's spread divided by the proved width (tightness)."""

    escapes: list[str] = field(default_factory=list)
    spread: dict[tuple[str, str], tuple[arb, arb]] = field(default_factory=dict)
    ratio: dict[tuple[str, str], float] = field(default_factory=dict)
    runs: int = 0
    rejected: int = 0


def _odd(rng: random.Random) -> fmpq:
    """A 'random instant': a rational in (0, 1) with a large odd denominator."""
    den = 2 * rng.randrange(10**5, 10**6) + 1
    return R(rng.randrange(1, den), den)


def _seeds(spec: Spec, rng: random.Random) -> list[list[fmpq]]:
    """Structured bang-bang seeds: every knob 0 or 1 by pattern (timing all early, all late or
    alternating; each channel's levels all low or all high; reactions as late as allowed),
    plus a few random ones."""
    m = n_knobs(spec)
    n = len(spec.commands)
    out = []
    for timing in (ZERO, ONE, None):
        for lin in (ZERO, ONE):
            for ang in (ZERO, ONE):
                u = [ZERO] * m
                for k in range(n):
                    u[1 + 2 * k] = u[2 + 2 * k] = R(k % 2) if timing is None else timing
                    for ci, level in enumerate((lin, ang)):
                        base = 1 + 2 * n + (k * len(CHANNELS) + ci) * PHASE_KNOBS
                        u[base] = ONE
                        for j in range(1, PHASE_KNOBS):
                            u[base + j] = level
                out.append(u)
    for _ in range(4):
        out.append([R(rng.randint(0, 1)) if rng.random() < 0.7 else _odd(rng) for _ in range(m)])
    return out


class Attacker:
    """Hill-climbs every (instant, coordinate, direction) objective against the kernel's boxes
    of one certificate. Every execution is re-checked by :func:`admissible` (``check_every``
    runs, and always the extremes and any escape)."""

    def __init__(self, spec: Spec, boxes: Boxes, rng: random.Random,
                 check_every: int = 1, samples: Sequence[fmpq] = (),
                 on_pose: Any = None) -> None:
        self.spec, self.boxes, self.rng = spec, boxes, rng
        self.check_every = check_every
        self.samples = list(samples)     # extra instants, seconds after T0
        self.on_pose = on_pose           # on_pose(execution, poses) -> list of problems
        self.result = AttackResult()
        self.best: dict[tuple[str, str, int], Extreme] = {}

    def _execution(self, u: Sequence[fmpq], steer: Steer | None) -> Execution | None:
        ex = realise(self.spec, u)
        if ex is not None and steer is not None:
            ex.signals["lin"] = steer_linear(self.spec, ex, steer)
        return ex

    def _check(self, u: Sequence[fmpq], steer: Steer | None) -> None:
        ex = self._execution(u, steer)
        assert ex is not None
        problems = admissible(self.spec, ex)
        assert not problems, f"the attacker built an inadmissible execution: {problems}"

    def evaluate(self, u: list[fmpq], steer: Steer | None = None
                 ) -> dict[str, dict[str, arb]] | None:
        ex = self._execution(u, steer)
        if ex is None:
            self.result.rejected += 1
            return None
        self.result.runs += 1
        if self.result.runs % self.check_every == 0:
            self._check(u, steer)
        ps = poses(self.spec, ex, samples=[ex.t0 + t for t in self.samples])
        if self.on_pose is not None:
            for problem in self.on_pose(ex, ps):
                self._check(u, steer)
                self.result.escapes.append(f"{problem} with knobs {[str(k) for k in u]}")
        for inst, coords in ps.items():
            box = self.boxes.get(inst)
            if box is None:
                continue
            for name, val in coords.items():
                lo, hi = box[name]
                if val.lower() > hi or val.upper() < lo:
                    self._check(u, steer)
                    self.result.escapes.append(
                        f"{inst}.{name} = {val} outside the proved [{lo}, {hi}] "
                        f"with knobs {[str(k) for k in u]}, steer {steer}")
                for sign in (1, -1):
                    key = (inst, name, sign)
                    cur = self.best.get(key)
                    if cur is None or sign * val.mid() > sign * cur.value.mid():
                        self.best[key] = Extreme(val, list(u), steer)
        return ps

    def steer_for(self, key: tuple[str, str, int]) -> Steer | None:
        """The linear-velocity steering of a position objective (None for headings)."""
        _, name, sign = key
        if name in ("theta", "phi"):
            return None
        with ctx.workprec(96):
            tx, ty = self.spec.target
            alpha = arb.atan2(arb(ty), arb(tx))
            gamma = {"x": arb(0), "y": arb.pi() / 2, "xp": alpha, "yp": alpha + arb.pi() / 2}
        return Steer(gamma[name], sign)

    @staticmethod
    def _score(ps: dict[str, dict[str, arb]] | None, key: tuple[str, str, int]) -> arb | None:
        if ps is None:
            return None
        inst, name, sign = key
        return sign * ps[inst][name].mid()

    def _move(self, u: list[fmpq]) -> list[fmpq]:
        """Change one to three knobs: to 0 or 1 (bang-bang), to an odd rational, or nudge
        (local search for switching instants)."""
        v = list(u)
        for _ in range(self.rng.choice((1, 1, 2, 3))):
            i = self.rng.randrange(len(v))
            r = self.rng.random()
            if r < 0.25:
                v[i] = R(self.rng.randint(0, 1))
            elif r < 0.4:
                v[i] = _odd(self.rng)
            else:
                step = R(1, 10 ** self.rng.randint(1, 4)) * _odd(self.rng)
                v[i] = min(ONE, max(ZERO, v[i] + step if self.rng.random() < 0.5 else v[i] - step))
        return v

    def climb(self, key: tuple[str, str, int], steps: int) -> None:
        """Improve the best execution for ``key``; accept moves that are not worse."""
        u = list(self.best[key].knobs)
        score = key[2] * self.best[key].value.mid()
        steer = self.steer_for(key)
        for _ in range(steps):
            v = self._move(u)
            s = self._score(self.evaluate(v, steer), key)
            if s is not None and s >= score:
                u, score = v, s

    def sweep(self, key: tuple[str, str, int]) -> None:
        """One coordinate sweep over every knob at {0, 1/2, 1}."""
        u = list(self.best[key].knobs)
        score = key[2] * self.best[key].value.mid()
        steer = self.steer_for(key)
        for i in range(len(u)):
            for val in (ZERO, R(1, 2), ONE):
                if u[i] == val:
                    continue
                v = list(u)
                v[i] = val
                s = self._score(self.evaluate(v, steer), key)
                if s is not None and s > score:
                    u, score = v, s

    def run(self, steps: int, sweeps: int = 1, instants: Iterable[str] = INSTANTS
            ) -> AttackResult:
        wanted = set(instants)
        seeds = _seeds(self.spec, self.rng)
        for u in seeds:
            self.evaluate(u)
        keys = [k for k in self.best if k[0] in wanted]
        for key in keys:
            steer = self.steer_for(key)
            if steer is not None:
                for u in seeds:
                    self.evaluate(u, steer)
            for _ in range(sweeps):
                self.sweep(key)
            self.climb(key, steps)
        for ext in self.best.values():
            self._check(ext.knobs, ext.steer)
        for (inst, name, sign), ext in self.best.items():
            lo_hi = self.result.spread.get((inst, name), (ext.value, ext.value))
            self.result.spread[(inst, name)] = ((lo_hi[0], ext.value) if sign > 0
                                                else (ext.value, lo_hi[1]))
        for (inst, name), (lo, hi) in self.result.spread.items():
            blo, bhi = self.boxes[inst][name]
            width = float((bhi - blo).mid())
            if width > 0:
                self.result.ratio[(inst, name)] = float((hi - lo).mid()) / width
        return self.result


def kernel_boxes(target: tuple[Fraction, Fraction], params: ICreateParams) -> Boxes:
    """The kernel's boxes for ``target`` (via the public ``certify_target``), as exact balls."""
    cert = certify_target(target, params, witness=False)
    return {name: {c: (arb(_r(iv.lo)), arb(_r(iv.hi))) for c, iv in box.coordinates().items()}
            for name, box in cert.proof.claim.boxes.items()}


def attack(target: tuple[Fraction, Fraction], params: ICreateParams, *, seed: int, steps: int,
           sweeps: int = 1, instants: Iterable[str] = INSTANTS, check_every: int = 1
           ) -> AttackResult:
    """Attack the kernel's certificate for ``target`` under ``params``."""
    spec = icreate_spec(target, params)
    return Attacker(spec, kernel_boxes(target, params), random.Random(seed),
                    check_every).run(steps, sweeps, instants)


def random_params(rng: random.Random) -> ICreateParams | None:
    """A random parameter set; ``None`` when it breaks a §2.5 hypothesis."""
    def q(lo: int, hi: int, den: int) -> Fraction:
        return Q(rng.randint(lo, hi), den)

    send_acc = q(1, 40, 1000)
    var = q(1, 40, 1000)
    reac = Q(0) if rng.random() < 0.15 else q(1, 400, 1000)
    mp = AffineMotorPrec(q(0, 5, 100), q(0, 3, 100), q(0, 15, 100), q(0, 5, 100))
    try:
        return ICreateParams(
            rotspeed=q(1, 20, 10), linspeed=q(1, 50, 100), del_res=rng.choice((10, 100, 1000)),
            del_eps=q(1, 100, 10000), delay=reac + 2 * (send_acc + var) + q(1, 1000, 1000),
            reac_time=reac, motor_prec=mp, proc_time=q(0, 50, 1000), send_time_acc=send_acc,
            expected_deliv_delay=q(1, 40, 1000), deliv_delay_var=var,
            min_gap=Q(1, 10**rng.randint(4, 7)))
    except (AssumptionError, InputError):
        return None


def random_target(rng: random.Random) -> tuple[Fraction, Fraction]:
    """Targets in every quadrant, on the axes, near the excluded disc, far away."""
    kind = rng.randrange(6)
    r = Q(rng.randint(1, 4000), 1000)
    sign = rng.choice((-1, 1))
    if kind == 0:
        return (r, Q(0))
    if kind == 1:
        return (-r, Q(0))
    if kind == 2:
        return (Q(0), sign * r)
    if kind == 3:   # tiny targets near the min radius, odd angles
        return (Q(rng.randint(-120, 120), 1000), Q(sign * rng.randint(0, 120), 1000))
    if kind == 4:   # almost on an axis: the turn is shorter than reacTime
        return (Q(sign * rng.randint(100, 3000), 1000), Q(rng.randint(-3, 3), 1000))
    return (Q(rng.randint(-4000, 4000), 1000), Q(rng.randint(-4000, 4000), 1000))


def random_schedule(rng: random.Random) -> tuple[Spec, UnicycleSchedule]:
    """A schedule that stresses the integrator rather than the iCreate: 3–6 commands with
    negative and fast speeds (several revolutions), wide and overlapping receive windows,
    large accuracies, reaction times from 0; the last command an exact stop."""
    n = rng.randint(3, 6)
    t = Q(rng.randint(0, 30), 100)
    cmds, vcs, wins = [], [], []
    prev_hi = t
    for k in range(n):
        # windows may overlap but stay in order (lo and hi non-decreasing)
        width = max(Q(rng.randint(0, 60), 100), prev_hi - t)
        prev_hi = t + width
        last = k == n - 1
        v = Q(0) if last else Q(rng.randint(-50, 50), 100)
        w = Q(0) if last else Q(rng.randint(-300, 300), 100)
        ev = Q(0) if last else Q(rng.randint(0, 10), 100)
        ew = Q(0) if last else Q(rng.randint(0, 50), 100)
        cmds.append(Command(ZERO, _r(v), _r(w), _r(ev), _r(ew)))
        vcs.append(VelocityCommand(QInterval(t, t + width), v, w, ev, ew))
        wins.append((_r(t), _r(t + width)))
        t = t + Q(rng.randint(0, 60), 100) + Q(rng.randint(10, 400), 100)
    reac = Q(0) if rng.random() < 0.2 else Q(rng.randint(1, 80), 100)
    ref = (Q(rng.randint(-5, 5)), Q(rng.choice((-1, 1)) * rng.randint(1, 5)))
    spec = Spec((_r(ref[0]), _r(ref[1])), tuple(cmds), _r(reac), ZERO, ZERO, ZERO, ONE,
                R(1, 10**6), tuple(wins))
    return spec, UnicycleSchedule(tuple(vcs), reac, reference=ref)


def schedule_boxes(schedule: UnicycleSchedule, budget: int = 20000) -> Boxes:
    """The kernel's boxes for a generic schedule (``mt1``… and ``rest``); a smaller refinement
    ``budget`` gives looser boxes, never unsound ones."""
    n = len(schedule.commands)
    proof = prove_reach(schedule, events={f"mt{k}": k for k in range(1, n)}, budget=budget)
    return {name: {c: (arb(_r(iv.lo)), arb(_r(iv.hi))) for c, iv in box.coordinates().items()}
            for name, box in proof.claim.boxes.items()}


# ---------------------------------------------------------------------------------------------
# Tests


def test_the_restated_spec_rejects_bad_executions() -> None:
    """:func:`admissible` can fail: every kind of violation is named (so the attack below cannot
    pass by generating behaviours that are not executions)."""
    spec = icreate_spec((Q(1), Q(1)), DEFAULT_PARAMS)
    ex = realise(spec, [R(1, 2)] * n_knobs(spec))
    assert ex is not None and admissible(spec, ex) == []
    tiny = R(1, 10**6)
    late = copy.deepcopy(ex)
    late.sends[1] += spec.acc + tiny
    late.receives[1] += spec.acc + tiny
    assert any("sendTimeAcc" in p for p in admissible(spec, late))
    slow = copy.deepcopy(ex)
    slow.receives[3] = slow.sends[3] + spec.deliv_hi + tiny
    assert any("accDelDelay" in p for p in admissible(spec, slow))
    fast_turn = copy.deepcopy(ex)
    fast_turn.signals["ang"] = [(ZERO, ZERO), (ex.receives[0], R(2))]
    assert any("transition leaves" in p or "not obeyed" in p
               for p in admissible(spec, fast_turn))
    creep = copy.deepcopy(ex)
    creep.signals["lin"] = [(ZERO, ZERO), (ex.receives[0] / 2, R(1, 1000)),
                            (ex.receives[0], ZERO)]
    assert any("before mt0" in p for p in admissible(spec, creep))
    lazy = copy.deepcopy(ex)
    lazy.signals["lin"] = [(ZERO, ZERO), (ex.receives[2] + spec.reac + R(1, 100), R(1, 10)),
                           (ex.receives[3] + spec.reac + R(1, 100), ZERO)]
    assert any("not obeyed within reacTime" in p for p in admissible(spec, lazy))


def test_closed_form_integration_against_known_poses() -> None:
    """The integrator on a hand-computed case: an arc of radius 2 through 1/2 rad, then 3 m
    straight at heading 1/2."""
    spec = icreate_spec((Q(1), Q(1)), DEFAULT_PARAMS)
    t = [R(k) for k in range(5)]
    ex = Execution(ZERO, t[1:], t[1:],
                   {"lin": [(ZERO, ZERO), (R(1), R(1)), (R(5), ZERO)],
                    "ang": [(ZERO, ZERO), (R(1), R(1, 2)), (R(2), ZERO)]})
    p = poses(spec, ex, prec=128)["rest"]
    with ctx.workprec(128):
        half = arb(1) / 2
        ex_x = 2 * half.sin() + 3 * half.cos()
        ex_y = 2 * (1 - half.cos()) + 3 * half.sin()
        assert (p["x"] - ex_x).contains(0) and (p["y"] - ex_y).contains(0)
        assert p["theta"].contains(half)
    assert p["x"].rad() < arb(10) ** -20


def test_a_box_that_misses_an_execution_is_reported() -> None:
    """The attack can fail: against a deliberately shrunk box it reports escapes."""
    target = (Q(1), Q(1))
    spec = icreate_spec(target, DEFAULT_PARAMS)
    boxes = kernel_boxes(target, DEFAULT_PARAMS)
    lo, hi = boxes["rest"]["xp"]
    boxes["rest"]["xp"] = (lo, hi - (hi - lo) / 10)
    res = Attacker(spec, boxes, random.Random(1)).run(steps=8, sweeps=0, instants=("rest",))
    assert any(e.startswith("rest.xp") for e in res.escapes)


CASES = [
    ((Q(1), Q(1)), DEFAULT_PARAMS),
    ((Q(-3, 2), Q(-1, 5)), DEFAULT_PARAMS.replace(reac_time=Q(3, 10), delay=Q(2))),
    ((Q(1, 10), Q(0)), DEFAULT_PARAMS),                    # on the axis: the turn takes 0 s
    ((Q(0), Q(-2)), DEFAULT_PARAMS.replace(reac_time=Q(0))),
    ((Q(-1), Q(1, 500)), DEFAULT_PARAMS.replace(
        motor_prec=AffineMotorPrec(Q(3, 100), Q(1, 50), Q(1, 10), Q(1, 25)))),
]


@pytest.mark.parametrize(("target", "params"), CASES)
def test_no_admissible_execution_escapes_the_proved_boxes(target: tuple[Fraction, Fraction],
                                                          params: ICreateParams) -> None:
    res = attack(target, params, seed=hash(target) % 1000, steps=15, sweeps=0,
                 instants=("mt3", "rest"))
    assert res.escapes == []
    assert res.runs > 200 and res.rejected < res.runs
    # the attack is a real one: it reaches most of every box (tightness ≥ 0.9 on the extremes
    # that matter, the heading and the along-track error)
    for inst in ("mt3", "rest"):
        assert res.ratio[(inst, "theta")] > 0.9, res.ratio
        assert res.ratio[(inst, "xp")] > 0.85, res.ratio


def test_random_parameter_sets() -> None:
    """A few random admissible parameter sets and targets (the benchmark runs hundreds)."""
    rng = random.Random(20240611)
    done = 0
    while done < 2:
        p = random_params(rng)
        t = random_target(rng)
        if p is None:
            continue
        try:
            p.check_target(Cart2D(*t))
        except AssumptionError:
            continue
        res = attack(t, p, seed=done, steps=10, sweeps=0, instants=("mt3", "rest"))
        assert res.escapes == [], (t, p)
        done += 1


def test_generic_schedules_stress_the_integrator() -> None:
    """Fast turns (several revolutions), reversing, overlapping windows, large accuracies:
    no escape from the kernel's boxes at any receive instant or at rest."""
    rng = random.Random(99)
    for i in range(2):
        spec, schedule = random_schedule(rng)
        n = len(spec.commands)
        inst = [f"mt{n - 1}", "rest"]
        res = Attacker(spec, schedule_boxes(schedule, budget=300), random.Random(i)).run(
            steps=4, sweeps=0, instants=inst)
        assert res.escapes == [], res.escapes[:2]
        assert res.runs > 100


def test_receive_intervals_contain_every_admissible_timing() -> None:
    """``receive_intervals`` (point and interval delays) against receive times built from the
    restated ``SwSemantics`` + ``accDelDelay`` + FIFO: every ordered timing lies inside."""
    rng = random.Random(17)
    for _ in range(40):
        n = rng.randint(1, 5)
        box = []
        for _ in range(n):
            lo = Q(rng.randint(0, 300), 100)
            box.append(QInterval(lo, lo + Q(rng.randint(0, 50), 100)))
        proc, acc = Q(rng.randint(0, 20), 1000), Q(rng.randint(0, 30), 1000)
        d_lo, d_hi = Q(rng.randint(-10, 20), 1000), Q(rng.randint(21, 60), 1000)
        ivs = receive_intervals(box, proc, acc, d_lo, d_hi)
        for _ in range(30):
            delays = [b.lo + b.width * Q(rng.randint(0, 8), 8) for b in box]
            total, prev_s, prev_r, ok = Q(0), Q(0), None, True
            recvs = []
            for d in delays:
                total += d
                s = proc + total + acc * Q(rng.randint(-8, 8), 8)
                delta = max(d_lo, Q(1, 10**6)) + (d_hi - max(d_lo, Q(1, 10**6))) * Q(
                    rng.randint(0, 8), 8)
                r = s + delta
                if s <= prev_s or (prev_r is not None and r <= prev_r):
                    ok = False          # not an execution (order); nothing to check
                    break
                prev_s, prev_r = s, r
                recvs.append(r)
            if ok:
                assert all(iv.lo <= r <= iv.hi for iv, r in zip(ivs, recvs, strict=True))


# -- the Proved token --------------------------------------------------------------------------


def _real_proof() -> Proved[Any]:
    return certify_target((Q(1), Q(1)), witness=False).proof


def test_proved_cannot_be_subclassed() -> None:
    with pytest.raises(TypeError, match="subclass"):
        type("Fake", (Proved,), {})


def test_proved_made_without_init_is_refused() -> None:
    forged = object.__new__(Proved)
    for name, value in (("_claim", _real_proof().claim), ("_method", "forged"),
                        ("_witness", None)):
        object.__setattr__(forged, name, value)
    with pytest.raises(VerificationError, match="kernel"):
        _ = forged.claim
    with pytest.raises(VerificationError, match="kernel"):
        _ = forged.label


def test_no_module_outside_the_kernel_uses_the_transport_door() -> None:
    """The old Dask transport door (``Proved.__reduce__`` → ``_restore``, which rebuilt a proof
    around any claim) is closed (``test_forgeries.py``); no module outside the kernel may name
    those hooks or the registry either, so it cannot come back from outside."""
    src = Path(roscert.__file__).resolve().parent
    kernel = src / "verify" / "_kernel"
    offenders = {}
    for path in src.rglob("*.py"):
        if kernel in path.parents:
            continue
        text = path.read_text(encoding="utf-8")
        found = [w for w in ("_restore", "__reduce__", "__reduce_ex__", "_ISSUED", "copyreg")
                 if w in text]
        if found:
            offenders[str(path.relative_to(src))] = found
    assert offenders == {}


def test_copies_of_a_real_proof_stay_valid() -> None:
    real = _real_proof()
    for dup in (copy.copy(real), copy.deepcopy(real)):
        assert dup.label == real.label and dup.method == real.method
        assert dup.claim.boxes.keys() == real.claim.boxes.keys()


# -- over all time: swept tubes and two-robot separation ---------------------------------------


def _tube_problems(tube: Any, names: dict[str, Fraction]) -> Any:
    """An ``on_pose`` check: every sampled pose (robot frame) lies in a swept piece covering
    its time."""
    def check(ex: Execution, ps: dict[str, dict[str, arb]]) -> list[str]:
        bad = []
        for name, t in names.items():
            p = ps[name]
            ok = False
            for piece in tube.pieces:
                if not piece.covers(t):
                    continue
                inside = True
                for coord, iv in (("x", piece.x), ("y", piece.y), ("theta", piece.theta)):
                    if p[coord].lower() > arb(_r(iv.hi)) or p[coord].upper() < arb(_r(iv.lo)):
                        inside = False
                ok = ok or inside
            if not ok:
                bad.append(f"pose at schedule time {t} outside the swept tube")
        return bad
    return check


def test_swept_tube_contains_every_sampled_pose() -> None:
    """``prove_sweep``: admissible poses at odd instants (inside reaction windows, at receive
    windows, long after rest) lie in a piece covering that instant."""
    target, params = (Q(1), Q(-1, 2)), DEFAULT_PARAMS.replace(reac_time=Q(1, 4))
    _, schedule = schedule_for(Cart2D(*target), params)
    rng = random.Random(5)
    times = [c.receive.lo + (c.receive.hi + params.reac_time - c.receive.lo) * Q(k, 7)
             for c in schedule.commands for k in range(8)]
    times += [Q(rng.randrange(1, 30 * 997), 997) for _ in range(20)]
    proof = prove_reach(schedule, samples=[Q(k, 2) for k in range(60)])
    tube = prove_sweep(proof).claim
    names = {f"s{i}": t for i, t in enumerate(times)}
    spec = icreate_spec(target, params)
    res = Attacker(spec, kernel_boxes(target, params), rng, samples=[_r(t) for t in times],
                   on_pose=_tube_problems(tube, names)).run(steps=3, sweeps=0,
                                                            instants=("rest",))
    assert res.escapes == [] and res.runs > 50


def test_separation_bound_holds_for_adversarial_pairs() -> None:
    """``separation_bound`` for the pair layout (A east from the origin, B north from
    (3/4, −3/4), both sent 3/2 m; B's controller gets its target ``W`` s after A's): the
    distance of every pair of adversarial executions at every sampled instant is at least the
    proved bound, and the bound is not vacuous (the closest pair comes within 10 cm of it)."""
    pa, pb = Placement(Q(0), Q(0), Q(1), Q(0)), Placement(Q(3, 4), Q(-3, 4), Q(0), Q(1))
    target = (Q(3, 2), Q(0))
    wait = Q(21)
    tubes, pools = [], []
    for shift, seed in ((Q(0), 1), (wait, 2)):
        params = DEFAULT_PARAMS.replace(proc_time=DEFAULT_PARAMS.proc_time + shift)
        _, schedule = schedule_for(Cart2D(*target), params)
        tubes.append(prove_sweep(prove_reach(schedule, samples=[Q(k, 4) for k in range(200)])))
        spec = icreate_spec(target, params)
        pool: list[dict[str, dict[str, arb]]] = []
        times = [_r(Q(k, 4)) for k in range(4 * 21, 4 * 42)]
        att = Attacker(spec, kernel_boxes(target, params), random.Random(seed), samples=times,
                       on_pose=lambda ex, ps, pool=pool: pool.append(ps) or [])
        att.run(steps=4, sweeps=0, instants=("rest",))
        pools.append(pool[::12])
    sep = separation_bound(tubes[0], pa, tubes[1], pb).claim
    closest = None
    for a in pools[0]:
        for b in pools[1]:
            for name in a:
                if not name.startswith("s"):
                    continue
                (ax, ay), (bx, by) = (pa.point(a[name]["x"], a[name]["y"]),
                                      pb.point(b[name]["x"], b[name]["y"]))
                d2 = (ax - bx) ** 2 + (ay - by) ** 2
                assert not d2 < arb(_r(sep.min_sq)), "closer than the proved separation"
                closest = d2 if closest is None or d2 < closest else closest
    assert closest is not None and sep.min_sq > 0
    gap = closest.sqrt() - arb(_r(sep.min_sq)).sqrt()
    assert gap < arb("0.1"), gap


# -- region certificates -----------------------------------------------------------------------


def test_region_bound_covers_targets_inside_it() -> None:
    """``certify_region`` on a small rectangle: for sampled targets (corners, edges, interior)
    every adversarial rest pose is within the region's proved distance and target-frame errors,
    and the single-target certificate's target-frame box fits inside them."""
    region = (Q(1), Q(9, 8), Q(1, 2), Q(5, 8))
    cert = certify_region(*region, witness=False, tolerance=Q(1, 40))
    assert cert.status == "converged" and not cert.failures
    assert cert.distance is not None and cert.xp_err is not None and cert.yp_err is not None
    dist, xe, ye = cert.distance, cert.xp_err, cert.yp_err
    rng = random.Random(3)
    targets = [(Q(1), Q(1, 2)), (Q(9, 8), Q(5, 8)), (Q(1), Q(5, 8)),
               (Q(1) + Q(rng.randrange(1, 999), 8000), Q(1, 2) + Q(rng.randrange(1, 999), 8000))]
    for target in targets:
        spec = icreate_spec(target, DEFAULT_PARAMS)
        with ctx.workprec(96):
            norm = arb(_r(target[0] ** 2 + target[1] ** 2)).sqrt()
            tx, ty = arb(_r(target[0])), arb(_r(target[1]))
        boxes: Boxes = {"rest": {
            "xp": (norm + arb(_r(xe.lo)), norm + arb(_r(xe.hi))),
            "yp": (arb(_r(ye.lo)), arb(_r(ye.hi))),
            "x": (tx - arb(_r(dist)), tx + arb(_r(dist))),
            "y": (ty - arb(_r(dist)), ty + arb(_r(dist))),
            "theta": (arb(-10), arb(10)), "phi": (arb(-10), arb(10))}}

        def within(ex: Execution, ps: dict[str, dict[str, arb]], tx: arb = tx, ty: arb = ty
                   ) -> list[str]:
            p = ps["rest"]
            d2 = (p["x"] - tx) ** 2 + (p["y"] - ty) ** 2
            return [] if not d2 > arb(_r(dist)) ** 2 else ["rest pose farther than the bound"]

        res = Attacker(spec, boxes, rng, on_pose=within).run(steps=4, sweeps=0,
                                                             instants=("rest",))
        assert res.escapes == [], (target, res.escapes[:2])
        single = certify_target(target, witness=False).final_box
        assert single.xp is not None and single.yp is not None
        with ctx.workprec(96):
            assert single.xp.lo >= lower_q_of(norm + arb(_r(xe.lo)))
            assert single.xp.hi <= upper_q_of(norm + arb(_r(xe.hi)))
        assert ye.lo <= single.yp.lo and single.yp.hi <= ye.hi


def lower_q_of(x: arb) -> Fraction:
    m, e = x.lower().man_exp()
    return Q(int(m)) * Q(2) ** int(e)


def upper_q_of(x: arb) -> Fraction:
    m, e = x.upper().man_exp()
    return Q(int(m)) * Q(2) ** int(e)


# -- F8: a device's commands from one sender across handler invocations -----------------------


def _two_invocation_cps(second_go: QInterval) -> Any:
    """A cart whose controller gets ``GO 1`` (drive 0.2 m/s, stop 5 s later) at t = 0.1 s and
    ``GO 1/2`` (creep at 0.1 m/s, no stop) at a time in ``second_go``. ``SwSemantics`` forbids
    the controller to take ``GO 1/2`` before it has sent its stop, and FIFO delivers the stop
    first, so in every execution the cart ends up creeping."""
    def program(d: Fraction) -> list[tuple[Fraction, Fraction]]:
        return [(Q(0), Q(1, 5)), (Q(5), Q(0))] if d == 1 else [(Q(0), Q(1, 10))]

    return cart_cps(program, second_go)


def test_two_invocation_cps_is_not_certified_proved() -> None:
    """The guard that holds today: the certificate of the F8 system is not ``proved`` (its
    nominal witness run is infeasible), although its kernel tube is wrong (next test)."""
    from roscert.certify import CertifiableSystem, Robot, StaysBelow

    cps = _two_invocation_cps(WIDE)
    cart = Robot("MOTOR", position=lambda physics: physics.x, radius=Q(1, 5))
    try:
        cert = CertifiableSystem("f8", cps, (cart,), StaysBelow("MOTOR", Q(3))).certify()
    except SpecError as exc:
        # since the F8 fix the schedule ends with the creep (FIFO order): the cart never
        # rests, so there is no rest box and certify refuses
        assert "no rest instant" in str(exc)
        return
    assert cert.label != "proved"


def test_cps_schedule_tube_contains_a_checked_execution() -> None:
    from roscert.sim import simulate
    from roscert.verify import cps_schedules

    cps = _two_invocation_cps(WIDE)
    schedule = cps_schedules(cps, ["MOTOR"])["MOTOR"]
    # an execution of the same CPS: the second GO sent at the end of its window
    late = simulate(_two_invocation_cps(QInterval.point(Q(51, 10))), "nominal")
    assert cps.check(late).ok
    assert [e.message.payload for e in late.trace.at("MOTOR")] == [Q(1, 5), Q(0), Q(1, 10)]
    # fixed (F8): the schedule is in the run's (FIFO) order and ends with the creep, so the
    # kernel refuses a rest tube instead of proving a false one (the old schedule ended with
    # the stop and its tube rested below 1.098 m). The tube check runs on a variant that
    # rests: tests/verify/test_cps_reach_order.py::test_tube_contains_a_checked_late_execution
    assert [c.linear for c in schedule.commands] == [Q(1, 5), Q(0), Q(1, 10)]
    for c, e in zip(schedule.commands, late.trace.at("MOTOR"), strict=True):
        assert c.receive.lo <= e.time <= c.receive.hi
    with pytest.raises(SpecError, match="no rest instant"):
        prove_sweep(prove_reach(schedule, samples=[Q(k, 2) for k in range(1, 12)]))
