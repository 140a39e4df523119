"""The two command-line options every distributable command shares."""

from __future__ import annotations

import argparse
from typing import TypedDict


class ClusterTarget(TypedDict):
    """Where to run: a scheduler address, a number of local workers, or neither (in-process)."""

    scheduler: str | None
    workers: int | None


def add_cluster_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--workers N`` and ``--scheduler ADDRESS`` (mutually exclusive) to ``parser``."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--workers", type=int, metavar="N",
                       help="run on a local Dask cluster of N worker processes (127.0.0.1 only)")
    group.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on the existing Dask cluster whose scheduler is at ADDRESS "
                            "(e.g. tcp://127.0.0.1:8786)")


def cluster_target(args: argparse.Namespace) -> ClusterTarget:
    """``{"scheduler": …, "workers": …}`` from parsed :func:`add_cluster_arguments` options, to pass
    on as keyword arguments of :func:`~roscert.distributed.run_chunks` and friends."""
    return ClusterTarget(scheduler=getattr(args, "scheduler", None),
                         workers=getattr(args, "workers", None))
