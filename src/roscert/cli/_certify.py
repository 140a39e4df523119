"""``roscert certify <robot> …`` and ``roscert simulate <robot> …``: one parser per command with a
robot sub-parser registry, so each robot registers itself with one line.

To add a robot, append ``"<robot>": "<module>"`` to :data:`CERTIFY_ROBOTS` and/or
:data:`SIMULATE_ROBOTS`; the module provides ``add_certify_arguments(parser)`` and
``run_certify(args) -> int`` (resp. ``add_simulate_arguments``/``run_simulate``). Modules are
imported when the parser is built; keep their top level light and import heavy code inside
``run_*``.
"""

from __future__ import annotations

import argparse
import importlib
from typing import Any

CERTIFY_ROBOTS: dict[str, str] = {
    "train": "roscert.cli._train",
    "pair": "roscert.cli._user_cps",
    "icreate": "roscert.cli._icreate",
}
SIMULATE_ROBOTS: dict[str, str] = {
    "train": "roscert.cli._train",
    "pair": "roscert.cli._user_cps",
    "icreate": "roscert.cli._icreate",
}


def _register(subparsers: Any, command: str, help_text: str, table: dict[str, str],
              kind: str) -> None:
    parser = subparsers.add_parser(command, help=help_text, description=help_text)
    robots = parser.add_subparsers(dest="robot", metavar="ROBOT", required=True,
                                   parser_class=type(parser))
    for name, module in table.items():
        mod = importlib.import_module(module)
        sub = robots.add_parser(name, help=f"{command} the {name} example")
        getattr(mod, f"add_{kind}_arguments")(sub)
        sub.set_defaults(func=getattr(mod, f"run_{kind}"))
    # also FILE.py:NAME, a user's own CPS
    importlib.import_module("roscert.cli._user_cps").install(robots, kind)


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    _register(subparsers, "certify", "prove (or refute) a robot example's property", CERTIFY_ROBOTS,
              "certify")
    _register(subparsers, "simulate", "run a simulation campaign of a robot example",
              SIMULATE_ROBOTS, "simulate")
