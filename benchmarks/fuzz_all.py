"""The fuzz campaign: ≥ 100,000 generated inputs across every input surface of roscert.

    python benchmarks/fuzz_all.py [--total N] [--only SURFACE,...] [--seed S] [--save]

Inputs come from the hypothesis strategies of ``tests/fuzz/surfaces.py`` (grammar-based,
structure-aware and byte-mutated from valid seeds), drawn with hypothesis' generation phase only
(no shrinking, no example database). Every input goes through :func:`surfaces.check_one`: the
answer must be a normal return or a one-line ``RoscertError`` (the CLI: exit 0/1/2, one stderr
line) within the surface's deadline. Prints one row per surface — inputs, accepted, rejected,
crashes, hangs, slowest answer, inputs/s — and, per distinct crash/hang signature, one example
(``--save`` keeps it under ``tests/corpus/<surface>/``). The peer column is hypothesis' own
cost: the same number of inputs drawn and discarded, so the ratio says what the checks cost.
Exit code 1 if anything crashed or hung.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "fuzz"))

from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from surfaces import SURFACES, Outcome, Surface, check_one, save_to_corpus  # noqa: E402

#: share of the total per surface (the slow ones — a bag read, a NodeRunner — get less)
WEIGHTS = {"expr": 20, "trace": 20, "rosmsg": 18, "params": 8, "icreate_params": 8, "cert": 8,
           "cli": 8, "bag": 6, "rosrunner": 4, "number": 12}


def _signature(out: Outcome) -> str:
    first = out.detail.splitlines()[0] if out.detail else out.kind
    frames = [ln.strip() for ln in out.detail.splitlines() if ln.strip().startswith("File ")]
    where = frames[-1] if frames else ""
    return f"{out.kind}: {first[:120]} @ {where[-90:]}"


def run_surface(surface: Surface, n: int, seed: int, save: bool) -> dict[str, object]:
    counts: Counter[str] = Counter()
    examples: dict[str, object] = {}
    slowest = 0.0

    @settings(max_examples=n, deadline=None, database=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck), derandomize=False)
    @given(surface.strategy)
    def body(x: object) -> None:
        nonlocal slowest
        out = check_one(surface, x)
        counts[out.kind] += 1
        slowest = max(slowest, out.seconds)
        if out.kind in ("crash", "hang"):
            sig = _signature(out)
            if sig not in examples:
                examples[sig] = x
                if save:
                    save_to_corpus(surface, x, out.kind)

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        body._hypothesis_internal_use_seed = seed  # type: ignore[attr-defined]
        body()
    dt = time.perf_counter() - t0

    # the peer: hypothesis drawing the same number of inputs and doing nothing with them
    @settings(max_examples=n, deadline=None, database=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(surface.strategy)
    def draw_only(x: object) -> None:
        pass

    t1 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        draw_only._hypothesis_internal_use_seed = seed  # type: ignore[attr-defined]
        draw_only()
    peer = time.perf_counter() - t1
    total = sum(counts.values())
    return {"inputs": total, "accepted": counts["accepted"], "rejected": counts["rejected"],
            "crash": counts["crash"], "hang": counts["hang"], "slowest": slowest,
            "rate": total / dt if dt else 0.0, "peer_rate": total / peer if peer else 0.0,
            "examples": examples}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--total", type=int, default=100_000, help="inputs in all (default 100000)")
    ap.add_argument("--only", default="", help="comma-separated surfaces (default: all)")
    ap.add_argument("--seed", type=int, default=7, help="hypothesis seed (default 7)")
    ap.add_argument("--save", action="store_true", help="save crash/hang examples to the corpus")
    args = ap.parse_args(argv)
    names = [s for s in args.only.split(",") if s] or list(WEIGHTS)
    weight = sum(WEIGHTS[s] for s in names)
    rows = []
    t0 = time.perf_counter()
    for name in names:
        n = max(1, args.total * WEIGHTS[name] // weight)
        r = run_surface(SURFACES[name], n, args.seed, args.save)
        rows.append((name, r))
        print(f"  {name}: {r['inputs']} inputs, {r['crash']} crashes, {r['hang']} hangs "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
    head = (f"{'surface':<10} {'inputs':>8} {'accepted':>9} {'rejected':>9} {'crash':>6} "
            f"{'hang':>5} {'slowest s':>10} {'inputs/s':>9} {'hypothesis draw/s':>18} {'ratio':>6}")
    print()
    print(head)
    print("-" * len(head))
    tot = Counter()
    for name, r in rows:
        for k in ("inputs", "accepted", "rejected", "crash", "hang"):
            tot[k] += int(r[k])  # type: ignore[call-overload]
        ratio = float(r["peer_rate"]) / float(r["rate"]) if r["rate"] else 0.0  # type: ignore[arg-type]
        print(f"{name:<10} {r['inputs']:>8} {r['accepted']:>9} {r['rejected']:>9} {r['crash']:>6} "
              f"{r['hang']:>5} {r['slowest']:>10.3f} {r['rate']:>9.0f} {r['peer_rate']:>18.0f} "
              f"{ratio:>6.1f}")
    print("-" * len(head))
    print(f"{'total':<10} {tot['inputs']:>8} {tot['accepted']:>9} {tot['rejected']:>9} "
          f"{tot['crash']:>6} {tot['hang']:>5}   ({time.perf_counter() - t0:.0f} s wall)")
    for name, r in rows:
        for sig, x in r["examples"].items():  # type: ignore[attr-defined]
            print(f"\n[{name}] {sig}\n    e.g. {x!r:.300}")
    return 1 if tot["crash"] or tot["hang"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
