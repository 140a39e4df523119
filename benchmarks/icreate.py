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
3. **Campaign speed**: adversarial runs per second of ``run_campaign`` (vectorised engine, the
   float check against the proved box included) against a naive per-run baseline — the same kind
   of adversarial run (corner receive times, bang-bang levels, ``reacTime/1000`` ramps)
   integrated with ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-10) piece by piece between the
   signals' kinks — measured in this run; the speed-up, the two engines' agreement on the nominal
   run, and the exact engine (discrete-event simulator + ``CPS.check``) for scale.

Run: ``python benchmarks/icreate.py [--quick] [--n N]``.
"""

from __future__ import annotations

import argparse
import functools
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
    """robotPureProgam directly on arb at one fixed precision that suffices here (flint's default
    53 bits, so no precision switch; the radius of ``r·delRes`` is checked against ``delEps``, so
    the ball's midpoint is a valid ``approximate``), rounded half down in integers
    (``Q2Zapprox``); constants and the four commands made once: the speed limit for this
    program on arb."""

    def __init__(self, p: Any = DEFAULT_PARAMS, prec: int = 53) -> None:
        self.p, self.prec, self.den = p, prec, p.del_res
        with ctx.workprec(prec):
            self.k_rot = arb(p.del_res) / arb(fmpq(p.rotspeed.numerator, p.rotspeed.denominator))
            self.k_trans = arb(p.del_res) / arb(fmpq(p.linspeed.numerator,
                                                     p.linspeed.denominator))
            self.eps = arb(fmpq(p.del_eps.numerator, p.del_eps.denominator))
            self.half_pi = arb.pi() / 2
        zero = Q(0)
        self.zero, self.stop, self.drive = zero, (zero, zero), (p.linspeed, zero)
        self.turn = {1: (zero, p.rotspeed), -1: (zero, -p.rotspeed)}

    def _round(self, b: arb) -> int:
        if not b.rad() <= self.eps:
            raise ArithmeticError("precision too low")
        m, e = b.mid().man_exp()
        num, k = int(m), -int(e)
        if k <= 0:
            return num << -k
        fl = num >> k
        return fl if 2 * (num - (fl << k)) <= 1 << k else fl + 1

    def __call__(self, x: Q, y: Q) -> list[tuple[Q, tuple]]:
        if ctx.prec != self.prec:
            raise ArithmeticError("run at the default precision")
        X, Y = arb(fmpq(x.numerator, x.denominator)), arb(fmpq(y.numerator, y.denominator))
        ny = y.numerator
        theta = arb.atan2(Y, X) if x.numerator != 0 else self.half_pi
        d1 = self._round(abs(theta) * self.k_rot)
        d3 = self._round((X * X + Y * Y).sqrt() * self.k_trans)
        den = self.den
        return [(self.zero, self.turn[-1 if ny < 0 else 1]), (Q(d1, den), self.stop),
                (self.p.delay, self.drive), (Q(d3, den), self.stop)]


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
    print(f"{'contender':<24} {'median µs':>10} {'p99 µs':>10} {'roscert/this (median)':>22} "
          f"{'roscert/this (p99)':>19}")
    for k in lat:
        print(f"{k:<24} {med[k]:>10.1f} {p99[k]:>10.1f} {med[r] / med[k]:>22.2f} "
              f"{p99[r] / p99[k]:>19.2f}")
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


class _Ramp:
    """One velocity signal after a command received at ``T``: hold ``a`` for ``h``, ramp linearly
    for ``tau`` to ``L``, hold (the shape ``unicycle_campaign`` realises)."""

    def __init__(self, T: float, a: float, L: float, h: float, tau: float) -> None:
        self.T, self.a, self.L, self.h, self.tau = T, a, L, h, tau

    def __call__(self, t: float) -> float:
        u = min(1.0, max(0.0, (t - self.T - self.h) / self.tau))
        return self.a + (self.L - self.a) * u


def _naive_run(inputs: dict[str, Any], times: list[float],
               shape: Callable[[int, int, float], tuple[float, float, float]],
               rtol: float = 1e-10) -> tuple[float, float, float]:
    """One run integrated with ``solve_ivp``, piece by piece between the signals' kinks (the
    integrator never steps over a kink). ``shape(k, j, value_before)`` gives command ``k``'s
    signal ``j`` (0 linear, 1 angular) as ``(L, h, tau)``."""
    from scipy.integrate import solve_ivp

    t_end = inputs["t_end"]
    cur = [0.0, 0.0]
    ramps: list[list[_Ramp]] = [[], []]
    for k, T in enumerate(times):
        nxt = times[k + 1] if k + 1 < len(times) else t_end
        for j in range(2):
            ramps[j].append(_Ramp(T, cur[j], *shape(k, j, cur[j])))
            cur[j] = ramps[j][-1](nxt)
    kinks = sorted({0.0, t_end, *(r.T + d for rs in ramps for r in rs
                                  for d in (0.0, r.h, r.h + r.tau))})

    def signal(j: int, t: float) -> float:
        active = [r for r in ramps[j] if r.T <= t]
        return active[-1](t) if active else 0.0

    def rhs(t: float, s: Any) -> list[float]:
        v = signal(0, t)
        return [v * math.cos(s[2]), v * math.sin(s[2]), signal(1, t)]

    state = [0.0, 0.0, 0.0]
    for a, b in zip(kinks, kinks[1:], strict=False):
        if a < b <= t_end:
            sol = solve_ivp(rhs, (a, b), state, rtol=rtol, atol=rtol * 1e-2)
            state = [float(v) for v in sol.y[:, -1]]
    return state[0], state[1], state[2]


def _bang_bang(inputs: dict[str, Any], dirs: list[tuple[int, int]], k: int, j: int,
               before: float) -> tuple[float, float, float]:
    """The adversarial shape: the edge ``v ± ε`` after a ``reacTime/1000`` ramp, or held at the
    old value for the reaction time when it is already beyond that edge."""
    R = inputs["reac_time"]
    L = inputs["commands"][k][j] + dirs[k][j] * inputs["eps"][k][j]
    beyond = before > L if dirs[k][j] > 0 else before < L
    return L, (R - R / 1000) if beyond else 0.0, R / 1000


def campaign_table(quick: bool) -> None:
    """Vectorised adversarial campaign vs a naive per-run solve_ivp baseline (same run)."""
    import numpy as np

    from roscert.robots.icreate import run_campaign
    from roscert.robots.icreate._campaign import _float_inputs

    target = (Q(1), Q(1))
    cert = certify_target(target)
    inputs = _float_inputs(cert)
    n_fast = 20000 if quick else 100000
    n_naive = 10 if quick else 40
    run_campaign(cert, "adversarial", 2000, seed=1, directed=False)          # warm-up
    fast = min((run_campaign(cert, "adversarial", n_fast, seed=s, directed=False)
                for s in range(1 if quick else 3)), key=lambda c: c.seconds)
    rng = np.random.default_rng(1)
    rest = cert.final_box.coordinates()
    up = [(1, 1)] * len(inputs["commands"])
    _naive_run(inputs, [lo for lo, _ in inputs["times"]],
               functools.partial(_bang_bang, inputs, up))                        # warm-up
    t0 = time.perf_counter()
    naive = []
    for _ in range(n_naive):
        times = [lo if rng.random() < 0.5 else hi for lo, hi in inputs["times"]]
        dirs = [(1 if rng.random() < 0.5 else -1, 1 if rng.random() < 0.5 else -1)
                for _ in inputs["commands"]]
        naive.append(_naive_run(inputs, times, functools.partial(_bang_bang, inputs, dirs)))
    naive_s = time.perf_counter() - t0
    inside = all(float(rest[k].lo) - 1e-7 <= v <= float(rest[k].hi) + 1e-7
                 for x, y, th in naive for k, v in (("x", x), ("y", y), ("theta", th)))
    # agreement on one identical curved run: midpoint receive times, every signal at its upper
    # edge (the drive turns at ε_ω), both engines
    mid = [(lo + hi) / 2 for lo, hi in inputs["times"]]
    one = unicycle_campaign(inputs["commands"], [(m, m) for m in mid], inputs["reac_time"],
                            inputs["eps"], 1, inputs["t_end"], strategy="adversarial",
                            directions=(1, 1))
    ivp = _naive_run(inputs, mid, functools.partial(_bang_bang, inputs, up), 1e-12)
    diff = max(abs(float(a[0]) - b) for a, b in zip((one.x, one.y, one.theta), ivp, strict=True))
    exact = run_campaign(cert, "adversarial", 12 if quick else 48, engine="exact")
    fast_rate, naive_rate = fast.runs / fast.seconds, n_naive / naive_s
    print("Campaign speed: adversarial runs for target (1, 1), defaults (final pose at rest, "
          "compared with the proved box)")
    print(f"{'contender':<44} {'runs':>7} {'seconds':>9} {'runs/s':>11} {'roscert/this':>13}")
    for name, runs, secs in (("roscert run_campaign (vectorised, numpy)", fast.runs, fast.seconds),
                             ("naive solve_ivp per run (RK45, rtol 1e-10)", n_naive, naive_s),
                             ("roscert exact engine (simulator + CPS.check)", exact.runs,
                              exact.seconds)):
        print(f"{name:<44} {runs:>7} {secs:>9.3f} {runs / secs:>11,.0f} "
              f"{fast_rate / (runs / secs):>13.1f}")
    print(f"speed-up over the naive baseline: {fast_rate / naive_rate:,.0f}x; target >= 10,000 "
          f"runs/s -> {'met' if fast_rate >= 10000 else 'NOT met'} ({fast_rate:,.0f} runs/s)")
    print(f"agreement on one curved run: max |vectorised − solve_ivp| = {diff:.1e} (x, y, θ); "
          f"every baseline run inside the proved box (±1e-7): {'yes' if inside else 'NO'}; "
          f"escapes: vectorised {fast.escapes}, exact {exact.escapes}")
    print()


def region_table(quick: bool) -> None:
    """Region certificate for ``[-5, 5]²`` minus ``|t| < 0.1`` in-process and on 2 Dask workers,
    against the peer "certify a grid of single targets" (certify_target without witness: not a
    proof for the region, only for its grid points), measured in the same run."""
    from roscert.robots.icreate import certify_region

    lo, hi = (Q(-1), Q(1)) if quick else (Q(-5), Q(5))
    print(f"Region certificate [{lo}, {hi}]², min radius 0.1 (proved bound on |rest - target|)")
    runs = {}
    for name, kw in (("in-process", {}), ("2 Dask workers", {"workers": 2})):
        t = time.perf_counter()
        c = certify_region(lo, hi, lo, hi, DEFAULT_PARAMS, min_radius=Q(1, 10), **kw)
        runs[name] = (time.perf_counter() - t, c)
    n = 5 if quick else 11
    pts = [(lo + (hi - lo) * Q(i, n - 1), lo + (hi - lo) * Q(j, n - 1))
           for i in range(n) for j in range(n)]
    pts = [p for p in pts if p[0] ** 2 + p[1] ** 2 >= Q(1, 100)]
    t = time.perf_counter()
    point_max = 0.0
    for p in pts:
        fb = certify_target(p, witness=False).final_box
        dx = max(abs(float(fb.x.lo - p[0])), abs(float(fb.x.hi - p[0])))
        dy = max(abs(float(fb.y.lo - p[1])), abs(float(fb.y.hi - p[1])))
        point_max = max(point_max, math.hypot(dx, dy))
    grid_s = time.perf_counter() - t
    print(f"{'run':<16} {'label':<8} {'seconds':>8} {'bound m':>9} {'ref m':>9} {'boxes':>6} "
          f"{'excluded':>8} {'evals':>6}")
    for name, (sec, c) in runs.items():
        ref = c.reference[1] if c.reference else Q(0)
        print(f"{name:<16} {c.label:<8} {sec:>8.2f} {float(c.distance or 0):>9.4f} "
              f"{float(ref):>9.4f} {len(c.proofs):>6} {len(c.excluded):>8} {c.evaluations:>6}")
    (s1, c1), (s2, c2) = runs["in-process"], runs["2 Dask workers"]
    print(f"peer: {len(pts)} single-target certificates (grid points only, world-box corner "
          f"distance {point_max:.4f} m) in {grid_s:.2f} s; region/peer time ratio "
          f"{s2 / grid_s:.2f} (2 workers), {s1 / grid_s:.2f} (in-process)")
    print(f"same worst bound with and without Dask: {c1.distance == c2.distance}; "
          f"<= 60 s on 2 workers: {'met' if s2 <= 60 else 'NOT met'} ({s2:.1f} s); "
          f"region bound - reference = {float((c1.distance or 0) - ref):.4f} m "
          f"(tolerance {float(c1.tolerance)} m)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--quick", action="store_true", help="fewer calls and runs")
    ap.add_argument("--n", type=int, default=None, help="handler calls per contender")
    args = ap.parse_args(argv)
    handler_table(args.n or (500 if args.quick else 5000))
    certify_table(args.quick)
    print()
    campaign_table(args.quick)
    print()
    region_table(args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
