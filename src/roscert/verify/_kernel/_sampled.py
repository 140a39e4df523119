"""KERNEL (TRUSTED) — closed-loop reachability of a sampled-data feedback loop on a line (design §3a,
extended to closed loops): a periodic sensor reads the robot's position, a software agent's
handler turns each reading into velocity commands, a ``changesTo`` actuator obeys them.

Model (:class:`SampledLoop`, built from a CPS by ``roscert.verify._closed_loop``): ``x' = v``,
``x(0) = 0``; ``v`` obeys the actuator's ``changesTo`` phases (``reacTime R``, accuracy
``motorPrec``); reading ``i`` is ``r_i`` with ``|r_i − x(t_i)| ≤ error`` at the exact sampling
instant ``t_i``, received by the controller in ``t_i + to_controller``; the handler's output ``j``
is received by the motor in ``t_i + to_controller + receive_intervals(...)[j]`` (kernel timing
rule), and every such window ends before ``t_{i+1}`` (checked).

Review notes (the argument)
---------------------------
1. **Cells.** The reachable set at a sampling instant ``t`` is a finite union of cells
   ``(X, P, s)``: the position lies in the exact interval ``X``; the velocity obeys the
   ``changesTo`` phase ``P`` (an :class:`~roscert.agents.EnvelopePhase`: start interval, value
   bounds before, target band, ``R``) of the latest command, which was received before ``t``; the
   handler's state is ``s`` (exact, or holding intervals). Every execution's state at ``t`` is in
   some cell (induction over the samples, below).
2. **Reading and handler.** In a cell the reading lies in ``[X.lo − e, X.hi + e]``. :func:`cover`
   (``_ivl.py``) runs the handler on sub-boxes covering it; a sub-box ``R'`` restricts the
   position to ``X ∩ [R'.lo − e, R'.hi + e]`` (the reading is within ``e`` of it). Each path's
   outputs are interval hulls of the concrete outputs; a command's target and accuracy are the
   actuator's ``components``/``motorPrec`` run on them, giving a band ``[lo, hi]`` that contains
   ``[c − ε(c), c + ε(c)]`` for every concrete command ``c``: the phase with target the band's
   centre and ``ε`` its half-width allows every behaviour each concrete command allows
   (``between`` and the settled band are monotone in the band).
3. **Between samples.** With the phases of the new commands appended (``before`` = the previous
   phase's transition bounds, or its band if surely settled, as ``_tube.py``), the velocity at
   every ``s ∈ [t_i, t_{i+1}]`` lies in ``VelocityEnvelope.bounds_at(s)``, constant between the
   envelope's breakpoints; exact rational sums bound ``x`` at every breakpoint and hence (it is
   linear between them) on the whole step: the step's swept piece.
4. **Merging.** Cells may be merged into one whose ``X``, start interval, ``before`` and band
   are the hulls (every bound above is monotone in them), and a phase surely settled at ``t ≥ R``
   is replaced by a canonical one started at 0 (its bounds from ``t`` on are the band alone).
   Only cells with the same handler state (compared by ``repr``) are merged.
5. **After the last sample.** The last commands arrive within one period; then no command
   arrives, the last phase governs forever. If every cell's last band is exactly ``{0}`` the
   position is constant from the latest settle time on: the last piece holds forever. Otherwise
   the claim covers ``[0, horizon]`` only.
7. **Rate-limited motor** (:class:`~roscert.physics.RateLimitedActuator`). A cell also holds
   the setpoint's interval ``G`` and the latest target's interval ``C``; ``approach`` is
   monotone in the start value, the target and (towards it) the time, so the setpoint at a
   receive time in ``[s_lo, s_hi]`` lies in the hull of the moved ends (``_moved``). The new
   command's phase: ``before`` = the band's hull over that setpoint interval, the band's hull
   over ``C'``, reaction time ``max |c − g| / max_accel`` over both intervals: during it the
   setpoint is between ``g(tm)`` and ``c`` (band edges are monotone in the setpoint), after it
   equals ``c``. So the ``changesTo`` phase contains every behaviour of the motor.
6. **Invariant.** If every cell at ``t_{k+1}`` is contained in a cell at ``t_k`` (same state,
   equal canonical phases with band ``{0}``, ``X ⊆ X'``) and the steps are time-invariant
   (canonical phases, periodic sampling), every later sample's set is inside the cells at
   ``t_k`` and every later position inside the step's swept piece: it holds forever.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from roscert.agents import EnvelopePhase, QInterval, SoftwareAgent, VelocityEnvelope
from roscert.errors import SpecError, VerificationError
from roscert.loe import Topic, mk_imm_mesg
from roscert.physics import RateLimitedActuator, VelocityActuator, approach
from roscert.verify._kernel._balls import rational_bounds
from roscert.verify._kernel._ivl import Ivl, cover, hull_of
from roscert.verify._kernel._proved import _KERNEL_TOKEN, Proved, Witness
from roscert.verify._kernel._sweep import SweptPiece, SweptTube
from roscert.verify._kernel._timing import receive_intervals

__all__ = ["ClosedLoopTube", "SampledLoop", "closed_loop_sweep", "prove_closed_loop"]

Q = Fraction
_METHOD = "closed-loop sampled reachability (line, changesTo)"
_GRID = 10**9   # cell positions are rounded outward to 1e-9 m


@dataclass(frozen=True)
class SampledLoop:
    """The kernel's input (module doc): the ``controller`` (its handler run on reading sets),
    the sensor's ``reading_topic``, ``payload`` (reading → payload), sampling instants
    ``samples`` (seconds, periodic with ``period``), ``error``; ``to_controller`` (seconds from a
    sampling instant to the controller's receive); the ``motor`` (one-signal
    :class:`~roscert.physics.VelocityActuator`) on ``command_topic`` with ``to_motor`` (the
    controller → motor link's delivery delay bounds, seconds)."""

    controller: SoftwareAgent[Any]
    reading_topic: Topic
    command_topic: Topic
    payload: Any
    samples: tuple[Fraction, ...]
    period: Fraction
    error: Fraction
    to_controller: QInterval
    motor: VelocityActuator | RateLimitedActuator
    to_motor: QInterval


@dataclass(frozen=True)
class ClosedLoopTube:
    """The claim: for every execution of the loop and every time ``t`` covered by a piece
    (``forever`` on the last: every ``t ≥`` its start; otherwise up to ``horizon``) the robot's
    position is in that piece's ``x`` (metres; ``y = θ = 0``: a line). ``invariant_at``: the
    sampling instant from which an inductive invariant closed the loop (``None``: none);
    ``cells`` the largest number of cells at one instant."""

    pieces: tuple[SweptPiece, ...]
    rest_time: Fraction
    horizon: Fraction | None
    invariant_at: Fraction | None = None
    cells: int = 0
    samples: int = 0

    def extent(self, placement: Any = None) -> tuple[QInterval, QInterval]:
        """World ``x`` and ``y`` hulls over the covered time (metres)."""
        from roscert.verify._kernel._sweep import Placement

        pl = placement if placement is not None else Placement()
        boxes = [pl.box(p.x, p.y) for p in self.pieces]
        return (QInterval(min(b[0].lo for b in boxes), max(b[0].hi for b in boxes)),
                QInterval(min(b[1].lo for b in boxes), max(b[1].hi for b in boxes)))

    def covered(self, t: Fraction) -> bool:
        return any(p.covers(t) for p in self.pieces)

    def witness_conflicts(self, witness: Witness) -> list[str]:
        """Witness poses ``"t=<p/q>"`` at a covered time that lie outside every covering piece
        (times the claim does not cover are not part of it)."""
        out: list[str] = []
        for name, pose in witness.poses.items():
            if not name.startswith("t="):
                continue
            t = Fraction(name[2:])
            if not self.covered(t):
                continue
            lo, hi = rational_bounds(pose[0], "witness pose")
            if not any(p.covers(t) and not (hi < p.x.lo or lo > p.x.hi) for p in self.pieces):
                out.append(f"pose at {name} is outside the closed-loop tube")
        return out


@dataclass
class _Cell:
    x: QInterval
    phase: EnvelopePhase
    state: Any
    #: rate-limited motor only: the setpoint's interval and the latest command's target interval
    g: QInterval | None = None
    cmd: QInterval | None = None
    key: str = field(default="")

    def __post_init__(self) -> None:
        self.key = repr(self.state)


def _phase(start: QInterval, end: QInterval | None, before: QInterval, lo: Fraction,
           hi: Fraction, r: Fraction) -> EnvelopePhase:
    return EnvelopePhase(start, end, before, (lo + hi) / 2, (hi - lo) / 2, r)


def _band(p: EnvelopePhase) -> tuple[Fraction, Fraction]:
    return p.target - p.eps, p.target + p.eps


def _ended(p: EnvelopePhase, end: QInterval) -> EnvelopePhase:
    return EnvelopePhase(p.start, end, p.before, p.target, p.eps, p.reaction_time)


def _canonical(p: EnvelopePhase, t: Fraction) -> EnvelopePhase:
    """A phase surely settled at ``t ≥ R``: the same bounds from ``t`` on, started at 0."""
    if p.end is None and p.settled_by() <= t and p.reaction_time <= t:
        lo, hi = _band(p)
        return EnvelopePhase(QInterval.point(0), None, QInterval(lo, hi), p.target, p.eps,
                             p.reaction_time)
    return p


def _hull_phase(a: EnvelopePhase, b: EnvelopePhase) -> EnvelopePhase:
    (al, ah), (bl, bh) = _band(a), _band(b)
    return _phase(a.start.hull(b.start), None, a.before.hull(b.before), min(al, bl),
                  max(ah, bh), a.reaction_time)


def _integrate(env: VelocityEnvelope, a: Fraction, b: Fraction, x: QInterval
               ) -> tuple[QInterval, QInterval]:
    """``x`` at ``b`` and the hull of ``x`` over ``[a, b]`` given ``x(a) ∈ x`` (note 3)."""
    pts = sorted({a, b} | {p for p in env.breakpoints() if a < p < b})
    lo, hi = x.lo, x.hi
    slo, shi = lo, hi
    for p, q in zip(pts, pts[1:], strict=False):
        v = env.bounds_at((p + q) / 2)
        lo += v.lo * (q - p)
        hi += v.hi * (q - p)
        slo, shi = min(slo, lo), max(shi, hi)
    return QInterval(lo, hi), QInterval(slo, shi)


def _hull_cells(cs: Sequence[_Cell]) -> _Cell:
    x, ph, g, cmd = cs[0].x, cs[0].phase, cs[0].g, cs[0].cmd
    for c in cs[1:]:
        x = x.hull(c.x)
        if c.phase != ph:
            ph = _hull_phase(ph, c.phase)
        if g is not None and c.g is not None and cmd is not None and c.cmd is not None:
            g, cmd = g.hull(c.g), cmd.hull(c.cmd)
    return _Cell(x, ph, cs[0].state, g, cmd)


def _merge(cells: list[_Cell], max_cells: int) -> list[_Cell]:
    """Merge equal-phase cells of one state; then, while there are more than ``max_cells``,
    merge runs of cells adjacent in position within each state (note 4)."""
    groups: dict[tuple[str, EnvelopePhase], list[_Cell]] = {}
    for c in cells:
        groups.setdefault((c.key, c.phase), []).append(c)
    out = [_hull_cells(g) for g in groups.values()]
    if len(out) <= max_cells:
        return out
    by_state: dict[str, list[_Cell]] = {}
    for c in out:
        by_state.setdefault(c.key, []).append(c)
    quota = max(1, max_cells // len(by_state))
    merged: list[_Cell] = []
    for g in by_state.values():
        g.sort(key=lambda c: (c.x.lo, c.x.hi))
        n = len(g)
        k = min(n, quota)
        for j in range(k):
            merged.append(_hull_cells(g[j * n // k:(j + 1) * n // k]))
    return merged


def _commands(loop: SampledLoop, outs: Sequence[Any]) -> list[tuple[Fraction, Fraction,
                                                                     Fraction]]:
    """``[(delay, band lo, band hi)]`` of the handler outputs on the command topic."""
    res = []
    for m in outs:
        if m.topic != loop.command_topic:
            raise VerificationError(f"the controller sends on {m.topic.name!r}",
                                    field="controller.publishes",
                                    allowed=f"{loop.command_topic.name} only")
        comps = list(loop.motor.components(m.payload))
        if len(comps) != 1:
            raise VerificationError("the motor must have one signal", field="motor.signals",
                                    allowed="one (a robot on a line)")
        c_lo, c_hi = hull_of(comps[0])
        if isinstance(loop.motor, RateLimitedActuator):   # the target itself (note 7)
            res.append((m.header.delay, c_lo, c_hi))
            continue
        precs = list(loop.motor.motor_prec(m.payload))
        _, e_hi = hull_of(precs[0])
        if hull_of(precs[0])[0] < 0:
            raise SpecError(f"motor_prec({m.payload!r}) may be negative", field="motor_prec",
                            allowed="rational >= 0")
        res.append((m.header.delay, c_lo - e_hi, c_hi + e_hi))
    return res


def _consolidate(paths: list[tuple[Ivl, tuple[Any, list[tuple[Fraction, Fraction, Fraction]]]]],
                 max_split: int) -> list[tuple[Ivl, Any, list[tuple[Fraction, Fraction,
                                                                  Fraction]]]]:
    """One cell's covering paths, merged (note 4) into at most ``max_split`` runs per handler
    state and command count, adjacent in reading: the hull of their readings and command bands
    (same delays)."""
    groups: dict[tuple[str, tuple[Fraction, ...]], list[tuple[Ivl, Any, list[Any]]]] = {}
    for sub, (s2, cmds) in paths:
        groups.setdefault((repr(s2), tuple(d for d, _, _ in cmds)), []).append((sub, s2, cmds))
    out: list[tuple[Ivl, Any, list[tuple[Fraction, Fraction, Fraction]]]] = []
    for g in groups.values():
        g.sort(key=lambda e: (e[0].lo, e[0].hi))
        n = len(g)
        k = min(n, max_split)
        for j in range(k):
            run = g[j * n // k:(j + 1) * n // k]
            lo = min(e[0].lo for e in run)
            hi = max(e[0].hi for e in run)
            cmds = [(d, min(e[2][i][1] for e in run), max(e[2][i][2] for e in run))
                    for i, (d, _, _) in enumerate(run[0][2])]
            out.append((Ivl(lo, hi), run[0][1], cmds))
    return out


def _outward(x: QInterval) -> QInterval:
    """``x`` widened to the grid of ``1/_GRID`` m (keeps the rationals short; only widens)."""
    return QInterval(Q(math.floor(x.lo * _GRID), _GRID), Q(math.ceil(x.hi * _GRID), _GRID))


def prove_closed_loop(loop: SampledLoop, *, max_cells: int = 48, max_split: int = 4,
                      min_width: Fraction | None = None,
                      stop: Callable[[ClosedLoopTube], bool] | None = None,
                      check_every: int = 5) -> Proved[ClosedLoopTube]:
    """The closed loop's reachable positions at every time (module notes), kernel-made.

    ``max_cells`` bounds the cells kept per instant, ``max_split`` the sub-cells one cell's
    reading is split into, ``min_width`` the narrowest reading box bisected for a branch on a
    derived value (default: the sensor error). ``stop`` — asked every ``check_every`` samples with
    the tube so far (data, not a proof): ``True`` ends the computation there (e.g. the property
    already fails on it); the result then covers that shorter horizon."""
    motor, ctl = loop.motor, loop.controller
    if len(motor.signals) != 1:
        raise VerificationError("the motor must have one signal", field="motor.signals",
                                allowed="one (a robot on a line)")
    assert motor.initial_values is not None
    R = Q(0) if isinstance(motor, RateLimitedActuator) else motor.reac_time
    width = min_width if min_width is not None else max(loop.error, Q(1, 10**6))
    if isinstance(motor, RateLimitedActuator):
        g0, c0 = motor.initial_values[0], motor.targets(motor.initial_cmd)[0]
        ph0 = EnvelopePhase(QInterval.point(0), None, _edges(motor, g0, g0), c0, Q(0),
                            abs(c0 - g0) / motor.max_accel[0])
        lo0, hi0 = _edges(motor, c0, c0).lo, _edges(motor, c0, c0).hi
        ph0 = _phase(ph0.start, None, ph0.before, lo0, hi0, ph0.reaction_time)
        cells = [_Cell(QInterval.point(0), ph0, ctl.initial_state, QInterval.point(g0),
                       QInterval.point(c0))]
    else:
        init = motor.phases_for(Q(0), None, motor.initial_cmd, list(motor.initial_values))
        cells = [_Cell(QInterval.point(0), init[motor.signals[0]], ctl.initial_state)]
    pieces: list[SweptPiece] = []
    prev: list[_Cell] | None = None
    peak = 1
    t = Q(0)
    times = list(loop.samples)

    def step(cs: list[_Cell], a: Fraction, b: Fraction,
             new: list[list[tuple[QInterval, Fraction, Fraction]]] | None
             ) -> tuple[list[_Cell], QInterval]:
        out: list[_Cell] = []
        sweep: QInterval | None = None
        for idx, c in enumerate(cs):
            phases = [c.phase]
            g, cmd, since = c.g, c.cmd, a
            for start, lo, hi in (new[idx] if new is not None else []):
                p = phases[-1]
                if isinstance(motor, RateLimitedActuator):   # note 7
                    assert g is not None and cmd is not None
                    if start.lo < since:
                        raise VerificationError(
                            f"two commands of one reading may arrive in either order of time "
                            f"({start} after {since} s)", field="controller",
                            allowed="one command per reading, or disjoint arrival windows")
                    rate = motor.max_accel[0]
                    gt = _moved(g, cmd, rate, start.lo - since, start.hi - since)
                    band = _edges(motor, lo, hi)
                    r = max(abs(hi - gt.lo), abs(gt.hi - lo)) / rate
                    phases[-1] = _ended(p, start)
                    phases.append(_phase(start, None, _edges(motor, gt.lo, gt.hi), band.lo,
                                         band.hi, r))
                    g, cmd, since = gt, QInterval(lo, hi), start.hi
                    g = _moved(gt, cmd, rate, Q(0), start.hi - start.lo)
                    continue
                before = (QInterval(*_band(p)) if start.lo >= p.settled_by()
                          else p.transition_bounds())
                phases[-1] = _ended(p, start)
                phases.append(_phase(start, None, before, lo, hi, R))
            env = VelocityEnvelope("v", phases[0].transition_bounds(), tuple(phases))
            x_b, sw = _integrate(env, a, b, c.x)
            sweep = sw if sweep is None else sweep.hull(sw)
            if g is not None and cmd is not None and isinstance(motor, RateLimitedActuator):
                g = _moved(g, cmd, motor.max_accel[0], b - since, b - since)
            out.append(_Cell(_outward(x_b), _canonical(phases[-1], b), c.state, g, cmd))
        assert sweep is not None
        return out, sweep

    # before the first sample: the initial command only
    cells, sw = step(cells, t, times[0], None)
    pieces.append(SweptPiece(QInterval(t, times[0]), sw, QInterval.point(0),
                             QInterval.point(0)))
    invariant_at: Fraction | None = None
    for i, ti in enumerate(times):
        if prev is not None and _contained(cells, prev):
            invariant_at = times[i - 1]
            last = pieces[-1]
            pieces[-1] = SweptPiece(last.time, last.x, last.y, last.theta, forever=True)
            break
        expanded: list[_Cell] = []
        news: list[list[tuple[QInterval, Fraction, Fraction]]] = []
        for c in cells:
            box = Ivl(c.x.lo - loop.error, c.x.hi + loop.error)

            def run(r: Ivl, c: _Cell = c) -> tuple[Any, list[tuple[Fraction, Fraction,
                                                                   Fraction]]]:
                msg = mk_imm_mesg(loop.reading_topic, loop.payload(r))
                s2, outs = ctl.handler.handle(c.state, msg)
                return s2, _commands(loop, outs)

            for sub, s2, cmds in _consolidate(cover(box, run, min_width=width), max_split):
                xs = QInterval(max(c.x.lo, sub.lo - loop.error),
                               min(c.x.hi, sub.hi + loop.error))
                rel = receive_intervals([d for d, _, _ in cmds], ctl.proc_time, ctl.timing_acc,
                                        loop.to_motor.lo, loop.to_motor.hi) if cmds else ()
                starts = []
                for (_, lo, hi), w in zip(cmds, rel, strict=True):
                    start = QInterval(ti + loop.to_controller.lo + w.lo,
                                      ti + loop.to_controller.hi + w.hi)
                    if start.hi >= ti + loop.period:
                        raise VerificationError(
                            f"a command answering the reading at {ti} s may arrive at "
                            f"{start.hi} s, after the next sample", field="latency",
                            allowed=f"commands delivered within the period {loop.period} s")
                    starts.append((start, lo, hi))
                expanded.append(_Cell(xs, c.phase, s2, c.g, c.cmd))
                news.append(starts)
        end = times[i + 1] if i + 1 < len(times) else ti + loop.period
        stepped, sw = step(expanded, ti, end, news)
        pieces.append(SweptPiece(QInterval(ti, end), sw, QInterval.point(0),
                                 QInterval.point(0)))
        prev, cells = cells, _merge(stepped, max_cells)
        peak = max(peak, len(expanded))
        t = end
        if stop is not None and (i + 1) % check_every == 0 and i + 1 < len(times):
            partial = ClosedLoopTube(tuple(pieces), t, t, None, peak, i + 1)
            if stop(partial):
                return Proved(partial, _METHOD, _KERNEL_TOKEN)
    horizon: Fraction | None = t
    rest = t
    if invariant_at is None:
        settle = max(c.phase.settled_by() for c in cells)
        if all(_band(c.phase) == (Q(0), Q(0)) for c in cells):
            if settle > t:
                cells, sw = step(cells, t, settle, None)
                pieces.append(SweptPiece(QInterval(t, settle), sw, QInterval.point(0),
                                         QInterval.point(0)))
                rest = settle
            x = cells[0].x
            for c in cells[1:]:
                x = x.hull(c.x)
            pieces.append(SweptPiece(QInterval.point(rest), x, QInterval.point(0),
                                     QInterval.point(0), forever=True))
            horizon = None
    else:
        horizon, rest = None, invariant_at
    claim = ClosedLoopTube(tuple(pieces), rest, horizon, invariant_at, peak, len(times))
    return Proved(claim, _METHOD, _KERNEL_TOKEN)


def _edges(motor: RateLimitedActuator, lo: Fraction, hi: Fraction) -> QInterval:
    """The tracking band's hull over setpoints in ``[lo, hi]`` (its edges are monotone)."""
    return QInterval(lo - motor.band(lo), hi + motor.band(hi))


def _moved(g: QInterval, c: QInterval, rate: Fraction, d_lo: Fraction, d_hi: Fraction
           ) -> QInterval:
    """The setpoint after ``d ∈ [d_lo, d_hi]`` seconds from ``g`` towards a target in ``c``
    (``approach`` is non-decreasing in ``g`` and ``c`` and monotone in ``d``)."""
    lo = min(approach(g.lo, c.lo, rate, d_lo), approach(g.lo, c.lo, rate, d_hi))
    hi = max(approach(g.hi, c.hi, rate, d_lo), approach(g.hi, c.hi, rate, d_hi))
    return QInterval(lo, hi)


def _contained(cells: list[_Cell], prev: list[_Cell]) -> bool:
    """Note 6: each cell inside a previous cell with the same state and canonical zero phase."""
    for c in cells:
        if _band(c.phase) != (Q(0), Q(0)) or c.phase.start != QInterval.point(0):
            return False
        if not any(p.key == c.key and p.phase == c.phase and p.x.lo <= c.x.lo
                   and c.x.hi <= p.x.hi and p.g == c.g and p.cmd == c.cmd for p in prev):
            return False
    return True


def closed_loop_sweep(proof: Proved[ClosedLoopTube]) -> Proved[SweptTube]:
    """A closed-loop tube that covers all time (``horizon is None``: at rest or closed by an
    invariant, notes 5–6) as the :class:`SweptTube` the property rules take: the same pieces,
    consecutive from 0, the last one forever from ``rest_time``."""
    if not isinstance(proof, Proved) or not isinstance(proof.claim, ClosedLoopTube):
        raise SpecError("not a closed-loop proof", field="proof",
                        allowed="the result of prove_closed_loop")
    c = proof.claim
    if c.horizon is not None or not c.pieces[-1].forever:
        raise VerificationError(f"the closed-loop tube ends at t = {c.horizon} s",
                                field="horizon", allowed="a tube covering all time")
    return Proved(SweptTube(c.pieces, c.rest_time), "closed-loop sweep", _KERNEL_TOKEN)
