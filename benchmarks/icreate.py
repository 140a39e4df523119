"""Benchmark: the iCreate go-to-point example (issue 4, first part).

1. **Handler latency** per target message at ``delRes = 1000``: the controller's real handler on
   exact reals (``roscert.reals``, ``PureHandler`` + messages), median and p99 µs, against the
   same program written with floats and written directly on raw python-flint (arb balls, one
   precision that suffices, no adaptivity, no messages) — measured interleaved in this run.
2. **Certification** of one target (``certify_target``: program, proof, witness, paper box)
   against the 1 s target, and **tightness**: proved width / adversarial spread per coordinate
   (x, y, θ, X', Y', φ) at ``mt3`` and at rest, beside the paper's box / spread at ``mt3``. The
   adversary is ``roscert.robots.icreate.adversarial_spread`` (objective-directed bang-bang) joined
   with ``roscert.sim.unicycle_campaign`` (random corners); its spread is a *tested* figure.

Run: ``python benchmarks/icreate.py [--quick] [--n N]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections.abc import Callable
from fractions import Fraction as Q
from typing import Any

from flint import arb, ctx, fmpq

from roscert.geometry import Cart2D
from roscert.loe import mk_imm_mesg
from roscert.robots.icreate import (
    DEFAULT_PARAMS,
    TARGETPOS,
    adversarial_spread,
    certify_target,
    controller,
    schedule_for,
)
from roscert.sim import unicycle_campaign

TARGETS = [(Q(1), Q(1)), (Q(-1), Q(1)), (Q(-1), Q(-1)), (Q(3), Q(4)), (Q(1, 10), Q(-2))]
COORDS = ("x", "y", "theta", "xp", "yp", "phi")


def _q2z(q: Any) -> int:
    """Q2Zapprox: nearest integer, halves rounded down (for Fractions and floats alike)."""
    fl = math.floor(q)
    return fl if q - fl <= 0.5 else fl + 1


def float_program(x: float, y: float, p: Any = DEFAULT_PARAMS) -> list[tuple[float, tuple]]:
    """robotPureProgam on floats (the unsafe baseline: no error bound on the rounding)."""
    rs, ls, den = float(p.rotspeed), float(p.linspeed), p.del_res
    theta = math.atan2(y, x) if x != 0 else (math.pi / 2 if y >= 0 else -math.pi / 2)
    sign = -1.0 if y < 0 else 1.0
    d1 = _q2z(abs(theta) / rs * den) / den
    d3 = _q2z(math.hypot(x, y) / ls * den) / den
    return [(0.0, (0.0, sign * rs)), (d1, (0.0, 0.0)), (float(p.delay), (ls, 0.0)),
            (d3, (0.0, 0.0))]


class RawFlintProgram:
    """robotPureProgam directly on arb at one fixed precision that suffices here (64 bits; the
    radius of ``r·delRes`` is checked against ``delEps``, so the ball's midpoint is a valid
    ``approximate``), constants converted once: the speed limit for this program on arb."""

    def __init__(self, p: Any = DEFAULT_PARAMS, prec: int = 64) -> None:
        self.p, self.prec = p, prec
        with ctx.workprec(prec):
            self.k_rot = arb(p.del_res) / arb(fmpq(p.rotspeed.numerator, p.rotspeed.denominator))
            self.k_trans = arb(p.del_res) / arb(fmpq(p.linspeed.numerator,
                                                     p.linspeed.denominator))
            self.eps = arb(fmpq(p.del_eps.numerator, p.del_eps.denominator))
            self.half = arb(1) / 2

    def _round(self, b: arb) -> int:
        if not b.rad() <= self.eps:
            raise ArithmeticError("precision too low")
        m = b.mid()
        fl = m.floor()
        r = fl if m - fl <= self.half else fl + 1
        return int(r.unique_fmpz())

    def __call__(self, x: Q, y: Q) -> list[tuple[Q, tuple]]:
        p = self.p
        old = ctx.prec
        ctx.prec = self.prec
        try:
            X, Y = arb(fmpq(x.numerator, x.denominator)), arb(fmpq(y.numerator, y.denominator))
            theta = arb.atan2(Y, X) if x != 0 else arb.pi() / (2 if y >= 0 else -2)
            d1 = self._round(abs(theta) * self.k_rot)
            d3 = self._round((X * X + Y * Y).sqrt() * self.k_trans)
        finally:
            ctx.prec = old
        den = p.del_res
        sign = -1 if y < 0 else 1
        return [(Q(0), (Q(0), sign * p.rotspeed)), (Q(d1, den), (Q(0), Q(0))),
                (p.delay, (p.linspeed, Q(0))), (Q(d3, den), (Q(0), Q(0)))]


raw_flint_program = RawFlintProgram()


def _latencies(fns: dict[str, Callable[[], Any]], n: int) -> dict[str, list[float]]:
    """Interleaved timings (µs) of each function, ``n`` calls each, after a warm-up."""
    for f in fns.values():
        for _ in range(50):
            f()
    out: dict[str, list[float]] = {k: [] for k in fns}
    clock = time.perf_counter_ns
    for _ in range(n):
        for k, f in fns.items():
            t = clock()
            f()
            out[k].append((clock() - t) / 1000)
    return out


def _p(v: list[float], q: float) -> float:
    s = sorted(v)
    return s[min(len(s) - 1, int(q * len(s)))]


def handler_table(n: int) -> None:
    agent = controller(DEFAULT_PARAMS)
    msg = mk_imm_mesg(TARGETPOS, Cart2D(Q(1), Q(1)))
    exact = agent.handler.handle(None, msg)[1]
    raw = raw_flint_program(Q(1), Q(1))
    assert [m.delay for m in exact] == [d for d, _ in raw], "raw flint disagrees with roscert"
    fl = float_program(1.0, 1.0)
    assert [float(m.delay) for m in exact] == [d for d, _ in fl]
    lat = _latencies({
        "roscert handler (Real)": lambda: agent.handler.handle(None, msg),
        "floats": lambda: float_program(1.0, 1.0),
        "raw python-flint": lambda: raw_flint_program(Q(1), Q(1)),
    }, n)
    med = {k: statistics.median(v) for k, v in lat.items()}
    p99 = {k: _p(v, 0.99) for k, v in lat.items()}
    r = "roscert handler (Real)"
    print(f"Handler latency per target message, target (1, 1), delRes {DEFAULT_PARAMS.del_res}, "
          f"{n} calls each (interleaved)")
    print(f"{'contender':<24} {'median µs':>10} {'p99 µs':>10} {'roscert/this (median)':>22}")
    for k in lat:
        print(f"{k:<24} {med[k]:>10.1f} {p99[k]:>10.1f} {med[r] / med[k]:>22.2f}")
    print(f"target: roscert handler median <= 30 µs -> {'met' if med[r] <= 30 else 'NOT met'} "
          f"({med[r]:.1f} µs)")
    print()


def _campaign_spread(target: tuple[Q, Q], n: int) -> dict[str, tuple[float, float]]:
    """Rest-pose extremes of the simulator's vectorised random-corner campaign."""
    _, s = schedule_for(Cart2D(*target), DEFAULT_PARAMS)
    cmds = [(float(c.linear), float(c.angular)) for c in s.commands]
    times = [(float(c.receive.lo), float(c.receive.hi)) for c in s.commands]
    eps = [(float(c.eps_linear), float(c.eps_angular)) for c in s.commands]
    t_end = float(s.commands[-1].receive.hi + s.reaction_time) + 1
    res = unicycle_campaign(cmds, times, float(s.reaction_time), eps, n, t_end, seed=1)
    x, y, th = res.x, res.y, res.theta
    a = math.atan2(float(target[1]), float(target[0]))
    vals = {"x": x, "y": y, "theta": th, "xp": math.cos(a) * x + math.sin(a) * y,
            "yp": math.cos(a) * y - math.sin(a) * x, "phi": th - a}
    return {k: (float(v.min()), float(v.max())) for k, v in vals.items()}


def certify_table(quick: bool) -> None:
    print("Certify one target (program + kernel proof + sim witness + paper box) and tightness")
    print("ratio = width / adversarial spread per coordinate (x, y, θ, X', Y', φ); worst and best "
          "coordinate shown")
    head = (f"{'target':<12} {'label':<7} {'certify s':>9} {'mt3 ours':>13} {'rest ours':>13} "
            f"{'mt3 paper':>13} {'adv runs':>8}")
    print(head)
    worst_all = 0.0
    slowest = 0.0
    for tx, ty in TARGETS:
        best_t = min(_time(lambda tx=tx, ty=ty: certify_target((tx, ty))) for _ in range(
            1 if quick else 3))
        c = certify_target((tx, ty))
        adv = adversarial_spread((tx, ty), DEFAULT_PARAMS, step=0.05 if quick else 0.02)
        camp = _campaign_spread((tx, ty), 2000 if quick else 20000)
        ext = {inst: dict(adv.extremes[inst]) for inst in ("mt3", "rest")}
        for k, (lo, hi) in camp.items():
            a_lo, a_hi = ext["rest"][k]
            ext["rest"][k] = (min(lo, a_lo), max(hi, a_hi))

        m_hi, m_lo = _ratios(c.mt3_box, ext["mt3"])
        r_hi, r_lo = _ratios(c.final_box, ext["rest"])
        p_hi, p_lo = _ratios(c.paper_box, ext["mt3"])
        worst_all = max(worst_all, m_hi, r_hi)
        slowest = max(slowest, best_t)
        name = f"({float(tx):g}, {float(ty):g})"
        print(f"{name:<12} {c.label:<7} {best_t:>9.3f} {m_lo:>6.3f}–{m_hi:<6.3f} "
              f"{r_lo:>6.3f}–{r_hi:<6.3f} {p_lo:>6.3f}–{p_hi:<6.3f} {adv.runs:>8}")
    print(f"targets: certify <= 1 s -> {'met' if slowest <= 1 else 'NOT met'} "
          f"(slowest {slowest:.3f} s); proved/adversary <= 1.2 -> "
          f"{'met' if worst_all <= 1.2 else 'NOT met'} (worst {worst_all:.3f}); the paper's box is "
          f"valid at mt3 only")


def _ratios(box: Any, ext: dict[str, tuple[float, float]]) -> tuple[float, float]:
    """(worst, best) over the coordinates of width / adversarial spread."""
    rs = [float(box.coordinates()[k].width) / (ext[k][1] - ext[k][0]) for k in COORDS]
    return max(rs), min(rs)


def _time(f: Callable[[], Any]) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--quick", action="store_true", help="fewer calls and runs")
    ap.add_argument("--n", type=int, default=None, help="handler calls per contender")
    args = ap.parse_args(argv)
    handler_table(args.n or (500 if args.quick else 5000))
    certify_table(args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
