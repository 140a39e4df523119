"""Optional peer: CoRN's fast reals (the arithmetic the ROSCoq paper's programs ran on), timed with
``vm_compute`` in ``coqc``, against roscert on the same computations in the same run.

* Many Digits problems CoRN's ``CR`` can express (C01 via ``tan = sin/cos``, C02, C03, C05):
  ``⌊x·10^N⌋`` from ``approximate x (1/10^N)``; roscert: ``approx(x, 10^-N)`` then the same floor.
  The two integers are compared (they may differ by one: both are within 10^-N of x).
  C04, C06, C07, C11, C12 are left out: CoRN has no ``atanh``/``asin``/``asinh`` on ``CR``, and
  ``exp(π√2011)`` / ``π^1000`` did not finish in minutes at 10 digits.
* The iCreate handler ``robotPureProgam`` (spec §2.4: ``polarTheta``, ``|target|``, ``tapprox``;
  the parameters of ``roscert.robots.icreate.DEFAULT_PARAMS``: ``delRes = 1000``,
  ``delEps = 1/10000``) on a batch of targets, written in Coq as the spec states it; roscert:
  ``robot_pure_program`` on exact reals. The outputs (the delays in ms) are compared.

Detected at run time: needs ``coqc`` and CoRN (Debian ``coq``, ``libcoq-corn``); otherwise the
table says "not installed". Run: ``python benchmarks/corn.py [--digits 10] [--targets 20]``.
Times from Coq's ``Time`` (the evaluation alone, not the file's loading).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from fractions import Fraction
from pathlib import Path

import roscert.reals as rr
from _table import Row, Table, print_rows
from roscert.geometry import Cart2D
from roscert.robots.icreate import DEFAULT_PARAMS, robot_pure_program

_PRELUDE = """\
Require Import CoRN.reals.fast.CRtrans.
Require Import CoRN.model.totalorder.QposMinMax.
Require Import Coq.QArith.Qround.
Require Import Coq.Lists.List.
Import ListNotations.
Local Open Scope Q_scope.
Definition eps (n : positive) : QposInf := Qpos2QposInf (1 # (Pos.pow 10 n)).
Definition digits (x : CR) (n : positive) : Z :=
  Qfloor (approximate x (eps n) * inject_Z (Z.pow 10 (Zpos n))).
Definition c01 : CR := let c := cos (inject_Q_CR 1) in (sin (sin c * CRinv_pos (1#2) (cos c)))%CR.
Definition c02 : CR := CRsqrt (CRe * CRinv_pos (3#1) CRpi)%CR.
Definition c03 : CR := sin (CRpower_N_bounded 3 (4#1) (CRe + 1))%CR.
Definition c05 : CR := exp (exp (rational_exp (1#2)))%CR.
(* spec §2.4: Q2Zapprox, tapprox (simpleApproximate), polarTheta, robotPureProgam *)
Definition Q2Zapprox (q:Q) : Z :=
  let f := Qfloor q in if Qle_bool (q - inject_Z f) (1#2) then f else (f + 1)%Z.
Definition tapprox (r:CR) (den:positive) (e:Qpos) : Q :=
  Q2Zapprox (approximate (scale (Zpos den # 1) r) (Qpos2QposInf e)) # den.
Definition polarTheta (x y : Q) : CR :=
  if Qeq_bool x 0 then scale (if Qle_bool 0 y then (1#2) else (-1#2)) CRpi
  else let a := rational_arctan (y / x) in
       if Qle_bool 0 x then a else (a + scale (if Qle_bool 0 y then 1 else -1) CRpi)%CR.
Definition robotPureProgam (rotspeed linspeed delay : Q) (delRes : positive) (delEps : Qpos)
    (x y : Q) : list (Q * (Q * Q)) :=
  let th := polarTheta x y in
  let rad := CRsqrt (inject_Q_CR (x * x + y * y)) in
  let w := (if Qle_bool 0 y then rotspeed else - rotspeed) in
  [(0, (0, w));
   (tapprox (scale (/ rotspeed) (CRabs th)) delRes delEps, (0, 0));
   (delay, (linspeed, 0));
   (tapprox (scale (/ linspeed) rad) delRes delEps, (0, 0))].
Definition durations (l : list (Q * (Q * Q))) : list Z :=
  map (fun p => Qfloor (fst p * 1000)) l.
"""

# Many Digits problems: (name, formula, roscert builder)
PROBLEMS = [
    ("C01", "sin(tan(cos 1))", lambda: rr.sin(rr.tan(rr.cos(1)))),
    ("C02", "sqrt(e/pi)", lambda: rr.sqrt(rr.e / rr.pi)),
    ("C03", "sin((e+1)^3)", lambda: rr.sin((rr.e + 1) ** 3)),
    ("C05", "exp(exp(exp(1/2)))", lambda: rr.exp(rr.exp(rr.exp(Fraction(1, 2))))),
]
P = DEFAULT_PARAMS  # rotspeed 1/2 rad/s, linspeed 1/10 m/s, delRes 1000, delEps 1/10000, delay 1 s


def _coq_q(q: Fraction) -> str:
    return f"({q.numerator}#{q.denominator})"


def targets(k: int) -> list[tuple[int, int]]:
    """``k`` integer targets (metres) around the robot, all four quadrants and both axes."""
    base = [(1, 1), (-1, 1), (-1, -1), (-2, 0), (0, -3), (3, -1), (2, 5), (-4, 3)]
    return [(x + (i // len(base)) * (1 if x >= 0 else -1), y)
            for i, (x, y) in enumerate(base[j % len(base)] for j in range(k))]


def corn_available() -> str | None:
    """``None`` when ``coqc`` with CoRN is usable, else why not."""
    if shutil.which("coqc") is None:
        return "not installed (coqc not found; Debian: apt-get install coq libcoq-corn)"
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "probe.v"
        f.write_text("Require Import CoRN.reals.fast.CRtrans.\n")
        r = subprocess.run(["coqc", str(f)], capture_output=True, text=True, timeout=120, cwd=d)
    if r.returncode != 0:
        return "not installed (coqc present, CoRN missing; Debian: apt-get install libcoq-corn)"
    return None


_TIME = re.compile(r"Finished transaction in ([0-9.]+) secs")


def run_coq(commands: list[str], timeout: float) -> list[tuple[str, float]]:
    """Evaluate each ``Time Eval vm_compute in …`` command; (printed value, seconds) per command."""
    src = _PRELUDE + "".join(f"Time Eval vm_compute in ({c}).\n" for c in commands)
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "bench.v"
        f.write_text(src)
        r = subprocess.run(["coqc", str(f)], capture_output=True, text=True, timeout=timeout,
                           cwd=d)
    if r.returncode != 0:
        raise RuntimeError(f"coqc failed: {r.stderr.strip()[-400:]}")
    out = []
    for block in r.stdout.split("Finished transaction")[:-1]:
        value = block.split("=", 1)[1].rsplit(":", 1)[0] if "=" in block else ""
        out.append(" ".join(value.split()))
    secs = [float(m) for m in _TIME.findall(r.stdout)]
    if len(secs) != len(commands):
        raise RuntimeError(f"coqc printed {len(secs)} timings for {len(commands)} commands")
    return list(zip(out, secs, strict=True))


def _best(fn: object, repeat: int = 5) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()  # type: ignore[operator]
        best = min(best, time.perf_counter() - t)
    return best


def _roscert_handler(x: int, y: int) -> list[Fraction]:
    """The delays of roscert's ``robot_pure_program`` (the iCreate example's real program)."""
    return [d for d, _ in robot_pure_program(Cart2D(Fraction(x), Fraction(y)), P)]


def rows(digits: int = 10, n_targets: int = 20, timeout: float = 240) -> Table:
    """The CoRN-peer table (or a "not installed" note)."""
    title = "CoRN fast reals (coqc vm_compute) — optional peer"
    why = corn_available()
    if why is not None:
        return Table(title, [], [f"CoRN peer: {why}."])
    cmds = [f"digits {name.lower()} {digits}" for name, _, _ in PROBLEMS]
    tg = targets(n_targets)
    prog = (f"robotPureProgam {_coq_q(P.rotspeed)} {_coq_q(P.linspeed)} {_coq_q(P.delay)} "
            f"{P.del_res} {_coq_q(P.del_eps)}")
    batch = "; ".join(f"durations ({prog} ({x}) ({y}))" for x, y in tg)
    cmds.append(f"[{batch}]")
    res = run_coq(cmds, timeout)
    out: list[Row] = []
    notes = [f"coqc {subprocess.run(['coqc', '--version'], capture_output=True, text=True).stdout.split()[5]}"
             f" with CoRN; ratio = roscert / CoRN (lower is faster for roscert)."]
    eps = Fraction(1, 10 ** digits)
    for (name, formula, build), (value, secs) in zip(PROBLEMS, res, strict=False):
        q = rr.approx(build(), eps)
        ours = (q.numerator * 10 ** digits) // q.denominator
        theirs = int(value.removesuffix("%Z"))
        if abs(ours - theirs) > 1:
            raise RuntimeError(f"{name}: roscert {ours} and CoRN {theirs} disagree")
        t = _best(lambda build=build: rr.approx(build(), eps))
        out.append(Row(f"{name} {formula}, {digits} digits", "ms", t * 1e3, secs * 1e3,
                       "CoRN CR (vm_compute)"))
    value, secs = res[-1]
    corn_vals = [int(v) for v in re.findall(r"-?\d+", value)]
    ours_vals = []
    for x, y in tg:
        ours_vals += [int(d * 1000) for d in _roscert_handler(x, y)]
    if corn_vals != ours_vals:
        raise RuntimeError("iCreate handler: roscert and CoRN outputs differ")
    t = _best(lambda: [_roscert_handler(x, y) for x, y in tg])
    out.append(Row(f"iCreate robotPureProgam, {len(tg)} targets (per call)", "ms",
                   t / len(tg) * 1e3, secs / len(tg) * 1e3, "CoRN CR (vm_compute)"))
    notes.append("Outputs compared: the Many Digits integers ⌊x·10^N⌋ agree to ±1, the handler's "
                 "rounded durations exactly.")
    notes.append("Not in CoRN's CR: atanh, asin, asinh (C06, C11, C12); exp(π√2011) (C04) and "
                 "π^1000 (C07) did not finish within minutes at 10 digits.")
    return Table(title, out, notes)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--digits", type=int, default=10)
    ap.add_argument("--targets", type=int, default=20)
    args = ap.parse_args(argv)
    table = rows(args.digits, args.targets)
    print(table.title)
    print_rows(table.rows)
    for n in table.notes:
        print(n)
    return 0


if __name__ == "__main__":
    sys.exit(main())
