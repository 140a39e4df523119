"""``roscert certify train`` and ``roscert simulate train`` (registered in ``cli._certify``)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from roscert.cli._args import check_runs, check_seed, print_certificate, print_json


def _params(args: argparse.Namespace) -> Any:
    from roscert.robots.train import TrainParams, load_params

    return load_params(args.params) if args.params else TrainParams()


def add_certify_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--params", metavar="FILE.toml", help="train parameters (TOML; rationals as "
                   "integers or 'p/q' strings); default: the spec's ConcreteValues")
    p.add_argument("--json", action="store_true", help="print the certificate as JSON")
    p.add_argument("--campaign", type=int, default=20, metavar="N",
                   help="adversarial runs for the 'tested' label (default 20, 0 = none)")
    p.add_argument("--refine", action="store_true", help="spend more effort closing an unknown: "
                   "8x the falsifier's search budget (192 simulations) and time")
    p.add_argument("--out", metavar="DIR", help="write the counterexample's sequence diagram "
                   "(SVG) and position plot (PNG) here when the property is refuted")


def run_certify(args: argparse.Namespace) -> int:
    from roscert.robots.train import certify, write_counterexample_pictures

    check_runs(args.campaign, "--campaign", low=0)
    cert = certify(_params(args), campaign_runs=args.campaign,
                   search_budget=192 if args.refine else 24)
    files: list[str] = []
    if cert.counterexample is not None and args.out:
        files = [str(f) for f in write_counterexample_pictures(cert.counterexample.run,
                                                                Path(args.out))]
    print_certificate(cert, files, as_json=args.json, files_under=("counterexample",))
    return 0 if cert.verdict == "proved" else 1


def add_simulate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--params", metavar="FILE.toml", help="train parameters (TOML)")
    p.add_argument("--runs", type=int, default=10, metavar="N", help="number of runs (default 10)")
    p.add_argument("--plant", default="nominal", choices=("nominal", "random", "adversarial"),
                   help="how the plant picks inside the specs (default nominal)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="first seed (default 0)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    from roscert.distributed import add_cluster_arguments

    add_cluster_arguments(p)


def _simulate_range(params: Any, plant: str, seeds: range) -> list[Any]:
    """Runs and their checks for one chunk of seeds (a Dask task when ``--workers``/``--scheduler``)."""
    from roscert.robots.train import campaign

    return [(r, r.check()) for r in campaign(params, plant, len(seeds), seed=seeds.start)]


def run_simulate(args: argparse.Namespace) -> int:
    import functools

    from roscert._progress import progress
    from roscert.distributed import cluster_target, map_seed_ranges

    check_runs(args.runs)
    check_seed(args.seed)
    params = _params(args)
    t0 = time.perf_counter()
    target = cluster_target(args)
    # Each run depends on its seed only, so the chunk size changes nothing but the overhead.
    chunk = 1 if target["workers"] is None and target["scheduler"] is None else 4
    with progress(args.runs, f"simulate train ({args.plant})", json_output=args.json,
                  unit="runs") as bar:
        done = map_seed_ranges(functools.partial(_simulate_range, params, args.plant), args.seed,
                               args.runs, chunk_size=chunk, on_done=bar.advance, **target)
    runs = [r for r, _ in done]
    reports = [rep for _, rep in done]
    dt = time.perf_counter() - t0
    rows = [{"seed": args.seed + i, "events": r.events, "checked": rep.ok,
             "max_pos": r.max_pos, "min_pos": r.min_pos, "clearance": r.clearance,
             "collided": r.collided, "TrainSafe": r.train_safe}
            for i, (r, rep) in enumerate(zip(runs, reports, strict=True))]
    bad = sum(1 for row in rows if not row["checked"] or row["collided"] or not row["TrainSafe"])
    if args.json:
        print_json({"plant": args.plant, "runs": [{k: str(v) if hasattr(v, "denominator") and
                                                   not isinstance(v, bool | int) else v
                                                   for k, v in row.items()} for row in rows],
                    "violations": bad,
                    "runs_per_second": round(len(runs) / dt, 2)})
    else:
        for row in rows:
            print(f"seed {row['seed']:>4}  {row['events']:>4} events  "
                  f"{'checked' if row['checked'] else 'SPEC VIOLATED'}  "
                  f"max|posX| {max(float(row['max_pos']), -float(row['min_pos'])):8.4f}  "
                  f"clearance {float(row['clearance']):8.4f}"
                  f"{'  COLLISION' if row['collided'] else ''}")
        print(f"{len(runs)} {args.plant} runs, {bad} with a violation, "
              f"{len(runs) / dt:.1f} runs/s")
    return 0 if bad == 0 else 1
