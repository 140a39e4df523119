"""Benchmark: roscert.reals vs raw python-flint (arb) vs mpmath.

1. **Many Digits** problems (C01–C07, C11, C12) to within 10^-N, N = 1,000 and 10,000 by default,
   best-of-K process CPU time, the contenders interleaved:

   * **roscert** — builds the expression from ``roscert.reals`` (fresh, nothing cached in the DAG)
     and calls ``approx(x, 10^-N)``: adaptive precision, guaranteed, a ``Fraction`` returned.
   * **flint** — the same formula written directly on ``arb`` at the *oracle* precision: the least
     working precision whose ball already has radius ≤ 10^-N (found before timing).  The limit:
     one evaluation, no adaptivity, no conversion of the result.
   * **mpmath** — the same formula at the same oracle precision (backend printed; ``gmpy`` with
     gmpy2), no error guarantee.  Like with like: both mpmath and roscert return a binary number
     (an ``mpf``, a dyadic ``Fraction``), neither converts to decimal digits.

2. **Robot hot path** (a ROS handler's arithmetic, small ε): ``approx(atan2(1,1)/(1/2), 10^-7)``,
   ``approx(sqrt(2)/(1/10), 10^-7)`` and the iCreate program ``robot_pure_program`` for the target
   (1, 1) (two ``tapprox(…, 1000, 1/10000)``), median of interleaved single calls, against the
   same formulas on raw arb at flint's default 53 bits (radius checked) with the midpoint turned
   into a ``Fraction`` (the delays rounded in integers for the program) and, for the two
   expressions, mpmath at 53 bits.

Usage: ``python benchmarks/reals.py [--digits 1000 10000] [--repeat K] [--calls N]
[--markdown FILE]``.  ``run(...)`` returns a :class:`_table.Table` for ``benchmarks/run_all``.
Targets: roscert ≤ 1.5× flint on every problem, ≥ 3× faster than mpmath on the median problem;
the iCreate handler ≤ 30 µs median.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import mpmath
from flint import arb, ctx, fmpq

import roscert.reals as rr
from roscert.geometry import Cart2D

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _table import Row, Table  # noqa: E402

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


def _time_best(fns: list[Callable[[], Any]], repeat: int) -> list[float]:
    """Best-of-``repeat`` CPU time (seconds, this process only: other work on a shared machine
    does not count) of each function, measured interleaved (A B C A B C …).  Each sample is the
    mean over enough calls to last ≥ 2 ms."""
    clock = time.process_time_ns
    loops = []
    for fn in fns:
        fn()  # warm-up (arb's and mpmath's constant caches)
        n = 1
        while True:
            t0 = clock()
            for _ in range(n):
                fn()
            if clock() - t0 >= 2_000_000:
                break
            n *= 2
        loops.append(n)
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            n = loops[i]
            t0 = clock()
            for _ in range(n):
                fn()
            best[i] = min(best[i], (clock() - t0) * 1e-9 / n)
    return best


def _time_median(fns: list[Callable[[], Any]], calls: int) -> list[float]:
    """Median wall time (seconds) of single calls of each function, interleaved."""
    for fn in fns:
        for _ in range(50):
            fn()
    clock = time.perf_counter_ns
    samples: list[list[int]] = [[] for _ in fns]
    for _ in range(calls):
        for i, fn in enumerate(fns):
            t0 = clock()
            fn()
            samples[i].append(clock() - t0)
    return [statistics.median(s) * 1e-9 for s in samples]


@dataclass
class DigitsResult:
    name: str
    text: str
    digits: int
    oracle_bits: int
    roscert: float  # seconds
    flint: float
    mpmath: float


@dataclass
class Contenders:
    """One problem at one digit count: 10^-n as an exact arb lower bound, the oracle precision
    (bits) and the three timed calls."""

    eps_arb: Any
    oracle_bits: int
    ours: Callable[[], Fraction]
    flint: Callable[[], Any]
    mpmath: Callable[[], Any]


def _contenders(problem: Problem, n: int) -> Contenders:
    """roscert's ``approx`` to 10^-n, raw arb and mpmath at the oracle precision."""
    _, _, build, raw, mpf = problem
    eps_q = Fraction(1, 10 ** n)
    with ctx.workprec(4 * n + 64):
        eps_arb = (arb(10) ** (-n)).lower()
    p = _oracle_prec(raw, eps_arb)

    def ours() -> Fraction:
        return rr.approx(build(), eps_q)

    def flint_once() -> Any:
        with ctx.workprec(p):
            return raw()

    def mp_once() -> Any:
        with mpmath.workprec(p):
            return mpf()

    return Contenders(eps_arb, p, ours, flint_once, mp_once)


def many_digits(digit_counts: list[int], repeat: int) -> list[DigitsResult]:
    """Time every problem at every digit count (see the module docstring)."""
    out = []
    for n in digit_counts:
        for problem in _problems():
            name, text, _, raw, mpf = problem
            c = _contenders(problem, n)
            # correctness cross-check (outside timing): all three agree to 10^-n
            q = c.ours()
            assert c.flint().rad() <= c.eps_arb
            with mpmath.workprec(c.oracle_bits + 64):
                diff = abs(mpmath.mpf(q.numerator) / q.denominator - mpf())
            assert diff <= mpmath.mpf(10) ** (-n) * 2, (name, n, diff)

            t_ours, t_flint, t_mp = _time_best([c.ours, c.flint, c.mpmath], repeat)
            out.append(DigitsResult(name, text, n, c.oracle_bits, t_ours, t_flint, t_mp))
    return out


# -- the floor of any Python layer over arb ---------------------------------------------------

class _Node:
    __slots__ = ("fn", "a", "ball")


def _c02_floor(n: int) -> Callable[[], Fraction]:
    """The least Python a guaranteed ``approx(sqrt(e/pi), 10^-n)`` needs on arb, inlined: two
    slot objects holding their 53-bit enclosures (the precision prediction's input), one pass at
    the predicted precision (precision set and restored), the radius check, the midpoint as a
    Fraction (no gcd).  No calls, no checks, no error handling: what roscert's per-approx cost
    is measured against."""
    t = (10 ** n - 1).bit_length()  # least t with 2^-t ≤ 10^-n
    lim = arb((1, -(t + 1)))
    e53, pi53 = arb.const_e(), arb.pi()

    def floor() -> Fraction:
        d = _Node()
        d.fn, d.ball = arb.__truediv__, e53 / pi53
        s = _Node()
        s.fn, s.a, s.ball = arb.sqrt, d, d.ball.sqrt()
        m, ex = s.ball.rad().man_exp()
        ctx.prec = 53 + int(ex) + m.bit_length() + t + 17
        b = (arb.const_e() / arb.pi()).sqrt()
        ctx.prec = 53
        assert b.rad() <= lim
        m, ex = b.mid().man_exp()
        f: Any = object.__new__(Fraction)
        f._numerator, f._denominator = int(m), 1 << -int(ex)
        return f  # type: ignore[no-any-return]

    return floor


def python_floor(digit_counts: list[int], repeat: int) -> list[str]:
    """C02, the problem with the least arb work, at each digit count: roscert, the inlined
    floor of :func:`_c02_floor` and raw flint, interleaved (best-of CPU time)."""
    (c02,) = [p for p in _problems() if p[0] == "C02"]
    lines = []
    for n in digit_counts:
        c = _contenders(c02, n)
        floor = _c02_floor(n)
        assert abs(floor() - c.ours()) <= 2 * Fraction(1, 10 ** n)
        t_ours, t_floor, t_flint = _time_best([c.ours, floor, c.flint], repeat)
        lines.append(f"C02 at {n} digits, the floor of any Python layer over arb (inlined, no "
                     f"calls or checks): {t_floor * 1e6:.1f} µs = {t_floor / t_flint:.2f}× flint "
                     f"({t_flint * 1e6:.1f} µs); roscert {t_ours * 1e6:.1f} µs = "
                     f"{t_ours / t_floor:.2f}× the floor")
    return lines


# -- robot hot path ---------------------------------------------------------------------------

_E7 = Fraction(1, 10 ** 7)
_HALF, _TENTH = Fraction(1, 2), Fraction(1, 10)


def _arb_q(b: Any) -> Fraction:
    m, e = b.mid().man_exp()
    mi, ei = int(m), int(e)
    return Fraction(mi << ei) if ei >= 0 else Fraction(mi, 1 << -ei)


# The raw peers run at flint's default 53 bits without switching precision (enough here, radius
# checked): the cheapest correct way to get these values from arb.
_ARB_E7 = arb(fmpq(1, 10 ** 7))
_ARB_HALF, _ARB_TENTH = arb(fmpq(1, 2)), arb(fmpq(1, 10))


def _raw_atan2() -> Fraction:
    b = arb.atan2(arb(1), arb(1)) / _ARB_HALF
    assert b.rad() <= _ARB_E7
    return _arb_q(b)


def _raw_sqrt() -> Fraction:
    b = arb(2).sqrt() / _ARB_TENTH
    assert b.rad() <= _ARB_E7
    return _arb_q(b)


def _mp_atan2() -> Any:
    with mpmath.workprec(53):
        return mpmath.atan2(1, 1) / (mpmath.mpf(1) / 2)


def _mp_sqrt() -> Any:
    with mpmath.workprec(53):
        return mpmath.sqrt(2) / (mpmath.mpf(1) / 10)


class _RawProgram:
    """The iCreate program's two delays on raw arb at flint's default 53 bits:
    ``|θ|·delRes/rotspeed`` and ``|target|·delRes/linspeed``, radius checked against delEps,
    midpoint rounded half down in integers (Q2Zapprox); constants converted once.  The limit for
    this arithmetic on arb."""

    def __init__(self, p: Any) -> None:
        with ctx.workprec(53):
            self.k_rot = arb(p.del_res) / arb(fmpq(p.rotspeed.numerator, p.rotspeed.denominator))
            self.k_trans = arb(p.del_res) / arb(fmpq(p.linspeed.numerator,
                                                     p.linspeed.denominator))
            self.eps = arb(fmpq(p.del_eps.numerator, p.del_eps.denominator))
        self.den = p.del_res

    def _round(self, b: Any) -> int:
        assert b.rad() <= self.eps
        m, e = b.mid().man_exp()
        num, k = int(m), -int(e)
        if k <= 0:
            return num << -k
        fl = num >> k
        return fl if 2 * (num - (fl << k)) <= 1 << k else fl + 1

    def __call__(self, x: Fraction, y: Fraction) -> tuple[Fraction, Fraction]:
        bx = arb(fmpq(x.numerator, x.denominator))
        by = arb(fmpq(y.numerator, y.denominator))
        d1 = self._round(abs(arb.atan2(by, bx)) * self.k_rot)
        d3 = self._round((bx * bx + by * by).sqrt() * self.k_trans)
        return Fraction(d1, self.den), Fraction(d3, self.den)


@dataclass
class HotResult:
    what: str
    roscert: float  # seconds, median
    flint: float
    mpmath: float | None


def hot_path(calls: int) -> tuple[list[HotResult], list[str]]:
    """Median single-call times of the robot-sized requests (see the module docstring), and
    notes (why the iCreate row is missing, if it is)."""
    def ours_atan2() -> Fraction:
        return rr.approx(rr.atan2(1, 1) / _HALF, _E7)

    def ours_sqrt() -> Fraction:
        return rr.approx(rr.sqrt(2) / _TENTH, _E7)

    # cross-checks: within 10^-7 of mpmath
    checks: list[tuple[Callable[[], Fraction], Callable[[], Any]]] = [
        (ours_atan2, lambda: mpmath.pi / 2), (ours_sqrt, lambda: 10 * mpmath.sqrt(2))]
    for ours, ref in checks:
        q = ours()
        with mpmath.workprec(128):
            assert abs(mpmath.mpf(q.numerator) / q.denominator - ref()) <= mpmath.mpf(10) ** -7

    a = _time_median([ours_atan2, _raw_atan2, _mp_atan2], calls)
    s = _time_median([ours_sqrt, _raw_sqrt, _mp_sqrt], calls)
    out = [HotResult("approx(atan2(1,1)/(1/2), 10^-7)", a[0], a[1], a[2]),
           HotResult("approx(sqrt(2)/(1/10), 10^-7)", s[0], s[1], s[2])]
    try:  # the example is another package: its breakage must not hide the figures above
        from roscert.robots.icreate import DEFAULT_PARAMS, robot_pure_program
    except ImportError as exc:
        return out, [f"iCreate program row missing: roscert.robots.icreate failed to import "
                     f"({exc})"]
    target = Cart2D(Fraction(1), Fraction(1))
    raw_program = _RawProgram(DEFAULT_PARAMS)

    def ours_program() -> Any:
        return robot_pure_program(target, DEFAULT_PARAMS)

    def raw_prog() -> tuple[Fraction, Fraction]:
        return raw_program(target.x, target.y)

    cmds = ours_program()
    assert (cmds[1][0], cmds[3][0]) == raw_prog(), "raw arb disagrees with roscert"
    g = _time_median([ours_program, raw_prog], calls)
    out.append(HotResult("iCreate robot_pure_program((1,1)): 2 × tapprox(·, 1000, 1/10000)",
                         g[0], g[1], None))
    return out, []


# -- reporting --------------------------------------------------------------------------------

_FLINT_PEER = "raw python-flint at the oracle precision"
_MP_PEER = f"mpmath ({mpmath.libmp.BACKEND}) at the same precision"


def _summary(res: list[DigitsResult], hot: list[HotResult]) -> list[str]:
    lines = []
    for n in sorted({r.digits for r in res}):
        rs = [r for r in res if r.digits == n]
        rf = [r.roscert / r.flint for r in rs]
        rm = [r.mpmath / r.roscert for r in rs]
        worst = max(rs, key=lambda r: r.roscert / r.flint)
        lines.append(f"{n} digits: roscert/flint max {max(rf):.2f} ({worst.name}), median "
                     f"{statistics.median(rf):.2f}; mpmath/roscert median "
                     f"{statistics.median(rm):.1f} (mpmath/flint median "
                     f"{statistics.median(r.mpmath / r.flint for r in rs):.1f})")
        # the excess over raw arb is a per-approx constant (DAG building with its 53-bit
        # enclosures, the precision switch, the radius check, the Fraction): it decides the
        # ratio only where the arb work itself is a few µs
        extra = sorted((r.roscert - r.flint) * 1e6 for r in rs)
        lines.append(f"{n} digits: roscert − flint per problem min {extra[0]:.1f} µs, median "
                     f"{statistics.median(extra):.1f} µs, max {extra[-1]:.1f} µs")
    for h in hot:
        lines.append(f"{h.what}: roscert {h.roscert * 1e6:.1f} µs median, raw arb "
                     f"{h.flint * 1e6:.1f} µs (×{h.roscert / h.flint:.2f})")
    lines.append("Targets: roscert/flint ≤ 1.5 on every problem; mpmath/roscert ≥ 3 on the median "
                 "problem; iCreate handler ≤ 30 µs median (here: the program's arithmetic alone).")
    lines.append("mpmath and roscert both return a binary value (mpf / dyadic Fraction), neither a "
                 "decimal string; only roscert's carries an error guarantee.")
    return lines


def text_report(res: list[DigitsResult], hot: list[HotResult]) -> str:
    """Side-by-side tables (markdown) and the summary."""
    lines = [f"mpmath backend: {mpmath.libmp.BACKEND}; python-flint threads: {ctx.threads}", "",
             "| problem | digits | oracle prec (bits) | roscert ms | flint ms | mpmath ms "
             "| roscert/flint | mpmath/roscert |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in res:
        lines.append(f"| {r.name} | {r.digits} | {r.oracle_bits} | {r.roscert * 1e3:.3f} | "
                     f"{r.flint * 1e3:.3f} | {r.mpmath * 1e3:.3f} | {r.roscert / r.flint:.2f} | "
                     f"{r.mpmath / r.roscert:.1f} |")
    if hot:
        lines += ["", "| robot hot path (median of single calls) | roscert µs | raw arb µs "
                      "| mpmath µs | roscert/arb |", "|---|---:|---:|---:|---:|"]
        for h in hot:
            mp = "—" if h.mpmath is None else f"{h.mpmath * 1e6:.1f}"
            lines.append(f"| {h.what} | {h.roscert * 1e6:.1f} | {h.flint * 1e6:.1f} | {mp} | "
                         f"{h.roscert / h.flint:.2f} |")
    return "\n".join(lines + [""] + _summary(res, hot))


def run(digit_counts: list[int] | None = None, repeat: int = 5, calls: int = 2000) -> Table:
    """All figures as a :class:`Table` (``benchmarks/run_all``): per problem and digit count a
    row against flint and one against mpmath (ms), then the hot-path rows (µs)."""
    res = many_digits(digit_counts or [1000, 10000], repeat)
    hot, hot_notes = hot_path(calls) if calls > 0 else ([], [])
    hot_notes = python_floor(digit_counts or [1000, 10000], repeat) + hot_notes
    rows = []
    for r in res:
        fig = f"{r.name} {r.text}, {r.digits} digits"
        rows.append(Row(fig, "ms", r.roscert * 1e3, r.flint * 1e3, _FLINT_PEER,
                        note=f"oracle {r.oracle_bits} bits"))
        rows.append(Row(fig, "ms", r.roscert * 1e3, r.mpmath * 1e3, _MP_PEER))
    for h in hot:
        rows.append(Row(h.what, "µs", h.roscert * 1e6, h.flint * 1e6,
                        "raw arb at 53 bits (+ Fraction)", note="median"))
        if h.mpmath is not None:
            rows.append(Row(h.what, "µs", h.roscert * 1e6, h.mpmath * 1e6,
                            "mpmath at 53 bits", note="median"))
    return Table("Real arithmetic: roscert.reals vs raw python-flint (arb) and mpmath", rows,
                 _summary(res, hot) + hot_notes)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--digits", type=int, nargs="+", default=[1000, 10000])
    ap.add_argument("--repeat", type=int, default=7, help="timed samples per measurement")
    ap.add_argument("--calls", type=int, default=3000,
                    help="single calls per hot-path contender (0: skip the hot path)")
    ap.add_argument("--markdown", metavar="FILE", help="also write the tables to FILE")
    args = ap.parse_args(argv)
    res = many_digits(args.digits, args.repeat)
    hot, hot_notes = hot_path(args.calls) if args.calls > 0 else ([], [])
    hot_notes = python_floor(args.digits, args.repeat) + hot_notes
    report = "\n".join([text_report(res, hot), *hot_notes])
    print(report)
    if args.markdown:
        with open(args.markdown, "w", encoding="utf-8") as fh:
            fh.write("# roscert.reals benchmark\n\n" + report + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
