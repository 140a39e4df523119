"""``roscert params ROBOT``: print a robot example's default parameters as a complete, commented
TOML file that the example's ``--params`` reads back (``--json``: as the certificate's params)."""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Any

from roscert.cli._args import print_json

# robot -> (package, what its file holds); each package's params_toml() prints its defaults.
ROBOTS: dict[str, tuple[str, str]] = {
    "icreate": ("roscert.robots.icreate", "the iCreate's parameters (every key required)"),
    "train": ("roscert.robots.train", "the train's parameters (spec §3 and docs/train.md's "
                                      "choices)"),
    "pair": ("roscert.robots.pair", "the two-robot pair: the iCreate's keys plus a [pair] "
                                    "table (wait, clearance)"),
}


def _run(args: argparse.Namespace) -> int:
    pkg = importlib.import_module(ROBOTS[args.robot][0])
    if args.json:
        print_json(pkg.params_json(pkg.DEFAULT_PARAMS) if args.robot == "icreate" else
                   pkg.TrainParams().to_dict() if args.robot == "train" else pkg.params_json())
    else:
        sys.stdout.write(pkg.params_toml())
    return 0


def register(subparsers: Any) -> None:
    """``roscert params ROBOT``: print a robot example's default parameters."""
    p = subparsers.add_parser("params", help="print an example's default parameters (TOML) to "
                                             "start a --params file from")
    robots = p.add_subparsers(dest="robot", metavar="ROBOT", required=True,
                              parser_class=type(p))
    for name, (_, what) in ROBOTS.items():
        r = robots.add_parser(name, help=what,
                              description=f"Print {what} as a commented TOML file that "
                                          f"`--params` reads back.")
        r.add_argument("--json", action="store_true",
                       help="print them as the certificate's params JSON instead")
        r.set_defaults(func=_run)
