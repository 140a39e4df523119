"""Campaigns and region certificates on a ``dask.distributed`` cluster (design §2, ``sim``).

Work is cut into chunks that depend only on the problem (seed ranges of a fixed size, a fixed
split of a region into sub-boxes), each chunk is computed by a pure function, and results are
merged in chunk order — so a run on N workers returns exactly what one process returns.

* :func:`run_chunks` — ``[fn(c) for c in chunks]`` in-process, on a new ``LocalCluster``
  (``workers=N``, 127.0.0.1 only, no dashboard) or on an existing scheduler (``scheduler=ADDR``).
* :func:`cluster` — the same choice as a context manager yielding a reusable ``Client``.
* :func:`seed_ranges`, :func:`chunk_seeds` — deterministic chunking of seeds.
* :func:`probe` — a no-op task (per-task overhead, out-of-order completion).
* :func:`worst` — the worst result in chunk order (ties: the first), for region certificates.
* :func:`map_seed_ranges` — a per-seed campaign ``fn(range) -> list`` in seed order.
* :func:`grid`, :func:`prove_region` — region certificates: a fixed split into sub-boxes, one
  task each, the worst sub-box reported.
* :func:`simulate_many_chunked`, :func:`unicycle_campaign_chunked` — the simulator's campaigns.
* :func:`add_cluster_arguments` — ``--workers N`` / ``--scheduler ADDR`` for CLI commands.
"""

from typing import TYPE_CHECKING

from roscert._lazy import lazy_names
from roscert.distributed._campaign import (
    DEFAULT_CHUNK,
    chunk_seeds,
    map_seed_ranges,
    simulate_many_chunked,
    unicycle_campaign_chunked,
)
from roscert.distributed._cli import add_cluster_arguments, cluster_target
from roscert.distributed._run import ProgressHook, cluster, probe, run_chunks, seed_ranges, worst

if TYPE_CHECKING:
    from roscert.distributed._region import Box, RegionResult, grid, prove_region

# The region part needs the verifier (numpy, the kernel): loaded on first use, so that the CLI,
# which adds the cluster options to every distributable command, starts fast.
__getattr__ = lazy_names(__name__, "_region",
                         frozenset({"Box", "RegionResult", "grid", "prove_region"}))

__all__ = [
    "Box",
    "RegionResult",
    "grid",
    "prove_region",
    "DEFAULT_CHUNK",
    "ProgressHook",
    "add_cluster_arguments",
    "chunk_seeds",
    "cluster",
    "cluster_target",
    "map_seed_ranges",
    "probe",
    "run_chunks",
    "seed_ranges",
    "simulate_many_chunked",
    "unicycle_campaign_chunked",
    "worst",
]
