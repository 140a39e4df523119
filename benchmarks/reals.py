"""Benchmark: roscert.reals vs raw python-flint (arb) vs mpmath on the Many Digits problems.

For each problem and each digit count N the three contenders compute the value to within 10^-N:

* **roscert** — builds the expression from ``roscert.reals`` (fresh, nothing cached in the DAG)
  and calls ``approx(x, 10^-N)``: adaptive precision, guaranteed result, rational returned.
* **flint** — the same formula written directly on ``arb`` at the *oracle* precision: the least
  working precision whose ball already has radius ≤ 10^-N (found before timing).  This is the
  limit: one evaluation, no adaptivity, no conversion.
* **mpmath** — the same formula at the same oracle precision (no error guarantee), with the
  backend printed (``gmpy`` when gmpy2 is installed).

Usage: ``python benchmarks/reals.py [--digits 1000 10000] [--markdown FILE] [--repeat K]``.
Targets: roscert ≤ 1.5× flint on every problem, ≥ 3× faster than mpmath on the median problem.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import mpmath
from flint import arb, ctx

import roscert.reals as rr

Problem = tuple[str, str, Callable[[], Any], Callable[[], Any], Callable[[], Any]]


def _problems() -> list[Problem]:
    mp = mpmath
    return [
        ("C01", "sin(tan(cos 1))",
         lambda: rr.sin(rr.tan(rr.cos(1))),
         lambda: arb(1).cos().tan().sin(),
         lambda: mp.sin(mp.tan(mp.cos(1)))),
        ("C02", "sqrt(e/pi)",
         lambda: rr.sqrt(rr.e / rr.pi),
         lambda: (arb.const_e() / arb.pi()).sqrt(),
         lambda: mp.sqrt(mp.e / mp.pi)),
        ("C03", "sin((e+1)^3)",
         lambda: rr.sin((rr.e + 1) ** 3),
         lambda: ((arb.const_e() + 1) ** 3).sin(),
         lambda: mp.sin((mp.e + 1) ** 3)),
        ("C04", "exp(pi*sqrt(2011))",
         lambda: rr.exp(rr.pi * rr.sqrt(2011)),
         lambda: (arb.pi() * arb(2011).sqrt()).exp(),
         lambda: mp.exp(mp.pi * mp.sqrt(2011))),
        ("C05", "exp(exp(exp(1/2)))",
         lambda: rr.exp(rr.exp(rr.exp(Fraction(1, 2)))),
         lambda: (arb(1) / 2).exp().exp().exp(),
         lambda: mp.exp(mp.exp(mp.exp(mp.mpf(1) / 2)))),
        ("C06", "atanh(1-atanh(1-atanh(1-atanh(1/pi))))",
         lambda: rr.atanh(1 - rr.atanh(1 - rr.atanh(1 - rr.atanh(1 / rr.pi)))),
         lambda: (1 - (1 - (1 - (1 / arb.pi()).atanh()).atanh()).atanh()).atanh(),
         lambda: mp.atanh(1 - mp.atanh(1 - mp.atanh(1 - mp.atanh(1 / mp.pi))))),
        ("C07", "pi^1000",
         lambda: rr.pi ** 1000,
         lambda: arb.pi() ** 1000,
         lambda: mp.pi ** 1000),
        ("C11", "tan(sqrt 2)+atanh(sin 1)",
         lambda: rr.tan(rr.sqrt(2)) + rr.atanh(rr.sin(1)),
         lambda: arb(2).sqrt().tan() + arb(1).sin().atanh(),
         lambda: mp.tan(mp.sqrt(2)) + mp.atanh(mp.sin(1))),
        ("C12", "asin(1/e^2)+asinh(e^2)",
         lambda: rr.asin(1 / rr.e ** 2) + rr.asinh(rr.e ** 2),
         lambda: (1 / arb.const_e() ** 2).asin() + (arb.const_e() ** 2).asinh(),
         lambda: mp.asin(1 / mp.e ** 2) + mp.asinh(mp.e ** 2)),
    ]


def _oracle_prec(flint_fn: Callable[[], Any], eps: Any) -> int:
    """Least precision (to 1 bit) at which the raw arb formula has radius ≤ eps."""
    def ok(p: int) -> bool:
        with ctx.workprec(p):
            b = flint_fn()
        return bool(b.is_finite() and b.rad() <= eps)

    hi = 64
    while not ok(hi):
        hi *= 2
    lo = hi // 2
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


def _time3(fns: list[Callable[[], Any]], repeat: int) -> list[float]:
    """Best-of-``repeat`` wall time (seconds) of each function, measured interleaved (A B C A B
    C …) so that load from other processes on a shared machine hits all of them alike.  Each
    sample is the mean over enough calls to last ≥ 2 ms."""
    loops = []
    for fn in fns:
        fn()  # warm-up (arb's and mpmath's constant caches, roscert's π/e nodes)
        n, t = 1, 0.0
        while True:
            t0 = time.perf_counter()
            for _ in range(n):
                fn()
            t = time.perf_counter() - t0
            if t >= 2e-3:
                break
            n *= 2
        loops.append(n)
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            n = loops[i]
            t0 = time.perf_counter()
            for _ in range(n):
                fn()
            best[i] = min(best[i], (time.perf_counter() - t0) / n)
    return best


def _fmt(seconds: float) -> str:
    return f"{seconds * 1e3:.3f}"


def run(digit_counts: list[int], repeat: int) -> str:
    lines = [
        f"mpmath backend: {mpmath.libmp.BACKEND}; python-flint threads: {ctx.threads}",
        "",
        "| problem | digits | oracle prec (bits) | roscert ms | flint ms | mpmath ms "
        "| roscert/flint | mpmath/roscert |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    summary: list[str] = []
    for n in digit_counts:
        eps_q = Fraction(1, 10 ** n)
        with ctx.workprec(4 * n + 64):
            eps_arb = (arb(10) ** (-n)).lower()
        ratios_flint, ratios_mp = [], []
        for name, _text, build, raw, mpf in _problems():
            p = _oracle_prec(raw, eps_arb)

            def ours(build: Callable[[], Any] = build, eps_q: Fraction = eps_q) -> Fraction:
                return rr.approx(build(), eps_q)

            def flint_once(raw: Callable[[], Any] = raw, p: int = p) -> Any:
                with ctx.workprec(p):
                    return raw()

            def mp_once(mpf: Callable[[], Any] = mpf, p: int = p) -> Any:
                with mpmath.workprec(p):
                    return mpf()

            # correctness cross-check (outside timing): all three agree to 10^-n
            q = ours()
            with ctx.workprec(p):
                fb = raw()
            assert fb.rad() <= eps_arb
            with mpmath.workprec(p + 64):
                ref = mpf()
                diff = abs(mpmath.mpf(q.numerator) / q.denominator - ref)
            assert diff <= mpmath.mpf(10) ** (-n) * 2, (name, n, diff)

            t_ours, t_flint, t_mp = _time3([ours, flint_once, mp_once], repeat)
            rf, rm = t_ours / t_flint, t_mp / t_ours
            ratios_flint.append(rf)
            ratios_mp.append(rm)
            lines.append(f"| {name} | {n} | {p} | {_fmt(t_ours)} | {_fmt(t_flint)} | {_fmt(t_mp)} "
                         f"| {rf:.2f} | {rm:.1f} |")
        summary.append(f"{n} digits: roscert/flint max {max(ratios_flint):.2f}, median "
                       f"{statistics.median(ratios_flint):.2f}; mpmath/roscert median "
                       f"{statistics.median(ratios_mp):.1f}, min {min(ratios_mp):.1f}")
    lines.append("")
    lines.extend(summary)
    lines.append("")
    lines.append("Targets: roscert/flint ≤ 1.5 on every problem; mpmath/roscert ≥ 3 on the median.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--digits", type=int, nargs="+", default=[1000, 10000])
    ap.add_argument("--repeat", type=int, default=7, help="timed calls per measurement")
    ap.add_argument("--markdown", metavar="FILE", help="also write the table to FILE")
    args = ap.parse_args(argv)
    table = run(args.digits, args.repeat)
    print(table)
    if args.markdown:
        with open(args.markdown, "w", encoding="utf-8") as fh:
            fh.write("# roscert.reals benchmark\n\n" + table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
