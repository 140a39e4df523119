"""``roscert demo``: the main job end to end, with nothing but the package (no ROS).

It sends the go-to-point program (ROSCoq ``icreateMoveToLoc``, spec §2) to the target (1, 1),
runs it in the simulator (the certificate's witness, checked by ``CPS.check``), proves where the
robot comes to rest, attacks the proof with a small adversarial campaign (exact simulator runs
and a vectorised float campaign with the directed search), prints the boxes and the tightness,
and writes the certificate page ``roscert-report/index.html`` (``--out DIR``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from roscert.cli._args import check_runs, check_seed, print_json

TARGET = (1, 1)
"""The demo's target (metres), the paper's third experiment."""


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("demo", help="certify the iCreate go-to-point program end to end "
                                           "(simulator, proof, adversarial campaign, report)",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", metavar="DIR", default="roscert-report",
                   help="where to write index.html and certificate.json (default roscert-report)")
    p.add_argument("--runs", type=int, default=20000, metavar="N",
                   help="vectorised adversarial runs (default 20000)")
    p.add_argument("--exact-runs", type=int, default=12, metavar="N",
                   help="exact simulator runs with the adversarial plant, each checked by "
                        "CPS.check and drawn in the plot (default 12)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="campaign seed (default 0)")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.set_defaults(func=run_demo)


def run_demo(args: argparse.Namespace) -> int:
    from roscert._progress import progress
    from roscert.cli._icreate import box_table, campaign_summary
    from roscert.robots.icreate import attack_and_report, certify_target

    check_runs(args.runs)
    check_runs(args.exact_runs, "--exact-runs")
    check_seed(args.seed)
    from roscert._io import output_dir

    output_dir(args.out, "--out")  # a bad --out fails now, not after the campaign
    t0 = time.perf_counter()
    say = (lambda _text: None) if args.json else print
    say(f"roscert demo: the iCreate go-to-point program (ROSCoq icreateMoveToLoc) to {TARGET}")
    cert = certify_target(TARGET)
    w = cert.witness
    say(f"  simulated and checked the nominal run ({w.source if w else 'no witness'}); the pose "
        f"boxes: {cert.label}, in {cert.seconds:.2f} s")
    total = args.exact_runs + args.runs
    with progress(total, "adversarial campaign", json_output=args.json, unit="runs") as bar:
        page, exact, floats = attack_and_report(
            Path(args.out), cert, exact=args.exact_runs, vectorised=args.runs, seed=args.seed,
            on_done=bar.advance, notes=("Made by `roscert demo`: target (1, 1), default "
                                        "parameters (docs/icreate-bounds.md).",))
    tight = floats.tightness(cert)
    seconds = time.perf_counter() - t0
    ok = cert.label == "proved" and exact.ok and floats.ok
    if args.json:

        print_json({"target": [str(TARGET[0]), str(TARGET[1])], "label": cert.label, "ok": ok,
                    "certificate": cert.to_json(),
                    "campaigns": [exact.to_json(cert), floats.to_json(cert)],
                    "tightness": tight, "report": str(page), "seconds": round(seconds, 3)})
        return 0 if ok else 1
    print(f"  exact campaign: {exact.runs} adversarial simulator runs, every one checked by "
          f"CPS.check: {exact.escapes} left the proved boxes [{exact.label}]")
    print(f"  vectorised campaign: {campaign_summary(floats)}")
    print()
    print(box_table(cert, tight))
    print()
    print("tightness = proved width at rest / the adversary's spread (1 = as tight as an "
          "admissible run gets); the paper's box holds at mt3 only")
    print(f"report: {page}   ({seconds:.1f} s)")
    print("next: roscert certify icreate --target -1,1   |   roscert simulate icreate "
          "--target 1,1 --runs 200 --plant adversarial")
    return 0 if ok else 1
