"""Dask benchmark: the same seeded campaign in one process and on LocalClusters of 1 and 2 worker
processes (results checked identical), and Dask's per-task overhead.

Figures (peer = the single-process run of the same chunks, measured in this run):

* wall time of an adversarial unicycle campaign of ``--runs`` runs (iCreate-like schedule, chunks
  of 8,192 runs) in one process and on 1 and 2 workers, best of interleaved rounds — the ratio is
  the inverse speed-up; cluster start-up is not included;
* per-task overhead: ``--tasks`` no-op tasks (:func:`roscert.distributed.probe`) through the
  2-worker cluster, per task, against a plain in-process call.

Run: ``python benchmarks/cluster.py [--runs 200000] [--tasks 400]``.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from _table import Row, Table, print_rows
from roscert.distributed import cluster, probe, run_chunks, unicycle_campaign_chunked

CMDS = [(0.0, 0.5), (0.0, 0.0), (0.1, 0.0), (0.0, 0.0)]
TIMES = [(1.0, 1.02), (2.571, 2.591), (3.571, 3.591), (17.713, 17.733)]
EPS = [(0.002, 0.01), (0.0, 0.0), (0.002, 0.005), (0.0, 0.0)]
CHUNK = 8192


def _campaign(runs: int, client: object = None) -> tuple[float, object]:
    t = time.perf_counter()
    res = unicycle_campaign_chunked(CMDS, TIMES, 0.2, EPS, runs, 18.0, seed=1, chunk_size=CHUNK,
                                    client=client)
    return time.perf_counter() - t, res


def rows(runs: int = 200_000, tasks: int = 400, rounds: int = 3) -> Table:
    out: list[Row] = []
    t_ref, ref = _campaign(runs)
    with cluster(workers=1) as c1, cluster(workers=2) as c2:
        c1.wait_for_workers(1, timeout=60)
        c2.wait_for_workers(2, timeout=60)
        for c in (c1, c2):
            _campaign(CHUNK, c)  # warm-up: imports numpy/roscert in the workers
        # Interleaved rounds, best of each: load from other work on a shared machine hits all
        # three alike.
        best = {0: t_ref, 1: float("inf"), 2: float("inf")}
        for _ in range(rounds):
            for n, c in ((0, None), (1, c1), (2, c2)):
                t_n, res = _campaign(runs, c)
                best[n] = min(best[n], t_n)
                for a, b in ((ref.x, res.x), (ref.y, res.y), (ref.theta, res.theta)):  # type: ignore[attr-defined]
                    if not np.array_equal(a, b):
                        raise RuntimeError(f"{n}-worker campaign differs from the single process")
        chunks = [(i, 0.0) for i in range(tasks)]
        run_chunks(probe, chunks[:20], client=c2)
        t = time.perf_counter()
        if run_chunks(probe, chunks, client=c2) != list(range(tasks)):
            raise RuntimeError("probe results out of order")
        t_task = (time.perf_counter() - t) / tasks
    for n in (1, 2):
        out.append(Row(f"campaign {runs:,} adversarial runs, {n} worker{'s' * (n > 1)}", "s",
                       best[n], best[0], "1 process, same chunks", "lower",
                       f"speed-up {best[0] / best[n]:.2f}×"))
    out.append(Row(f"campaign {runs:,} runs, 2 workers vs 1 worker", "s", best[2], best[1],
                   "1 Dask worker", "lower", f"speed-up {best[1] / best[2]:.2f}×"))
    t = time.perf_counter()
    for i in range(tasks):
        probe((i, 0.0))
    t_call = (time.perf_counter() - t) / tasks
    out.append(Row(f"per-task overhead, {tasks} no-op tasks on 2 workers", "ms", t_task * 1e3,
                   t_call * 1e3, "in-process call"))
    notes = [f"Best of {rounds} interleaved rounds; LocalCluster start-up is not included.",
             f"Chunks of {CHUNK:,} runs; every distributed result was checked equal (bit for bit) "
             "to the single-process one.",
             "Dask workers run numpy with one BLAS thread (Dask's default), the single process "
             "may use both cores; on a shared 2-core machine the 2-worker speed-up is bounded by "
             "the cores the other work leaves free."]
    return Table("Dask", out, notes)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--runs", type=int, default=200_000)
    ap.add_argument("--tasks", type=int, default=400)
    args = ap.parse_args(argv)
    table = rows(args.runs, args.tasks)
    print_rows(table.rows)
    for n in table.notes:
        print(n)
    return 0


if __name__ == "__main__":
    sys.exit(main())
