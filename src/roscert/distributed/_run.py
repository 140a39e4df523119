"""Run independent chunks of work in this process or on a ``dask.distributed`` cluster.

The one rule that makes a distributed result equal to the single-process one: the caller cuts
the work into chunks that do not depend on the number of workers (seed ranges of a fixed size,
sub-boxes of a fixed split), every chunk is a pure function of its description, and the results
come back **in chunk order** whatever order the workers finish in.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from roscert.errors import InputError

C = TypeVar("C")
R = TypeVar("R")
T = TypeVar("T")

ProgressHook = Callable[[int], None]
"""Called with the index (in ``chunks``) of each chunk as it finishes (for a progress bar)."""

MAX_LOCAL_WORKERS = max(4, 4 * (os.cpu_count() or 1))
"""Most worker processes a ``LocalCluster`` may start: beyond a few per core they only add
start-up time and memory (each is a Python process with numpy loaded)."""


def _check_target(scheduler: str | None, workers: int | None) -> None:
    if scheduler is not None and workers is not None:
        raise InputError("give either a scheduler address or a number of local workers, not both",
                         field="--scheduler/--workers", allowed="one of them, or neither")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or not 1 <= workers <= MAX_LOCAL_WORKERS):
        raise InputError(f"workers must be an integer in 1..{MAX_LOCAL_WORKERS}, got {workers!r}",
                         field="--workers", allowed=f"integer 1..{MAX_LOCAL_WORKERS} "
                         f"(4 per core of this machine)")
    if scheduler is not None and (not isinstance(scheduler, str) or not scheduler.strip()):
        raise InputError(f"scheduler must be an address such as tcp://127.0.0.1:8786, got "
                         f"{scheduler!r}", field="--scheduler", allowed="host:port or tcp://host:port")


def _distributed() -> Any:
    # Imported on use (it is heavy) and typed as Any: dask.distributed's API is untyped.
    return importlib.import_module("distributed")


@contextlib.contextmanager
def cluster(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client`` for the duration of the block, or ``None`` for in-process runs.

    ``scheduler`` connects to an existing cluster at that address (left running afterwards);
    ``workers = N`` starts a ``LocalCluster`` of ``N`` single-threaded worker *processes* bound to
    127.0.0.1 with the dashboard disabled, and stops it afterwards. Neither: ``None``.
    """
    _check_target(scheduler, workers)
    if scheduler is None and workers is None:
        yield None
        return
    dist = _distributed()
    Client, LocalCluster = dist.Client, dist.LocalCluster
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except Exception as exc:  # noqa: BLE001 — a peer that is not a Dask scheduler can make
            # the handshake fail in any way (a garbage frame length once asked numpy for 3 EiB)
            raise InputError(f"cannot connect to the Dask scheduler at {scheduler!r}: "
                             f"{type(exc).__name__}: {exc}", field="--scheduler",
                             allowed="address of a running scheduler") from exc
        try:
            yield client
        finally:
            client.close()
        return
    # Dashboard off; the scheduler's small HTTP server (health, metrics) on a free loopback
    # port instead of 8787, so that two clusters do not collide.
    # Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 in the workers, which makes glibc return
    # numpy's large temporaries to the OS on every free: the vectorised campaign ran 2.6× slower.
    # Unset (None) it for the workers of our own cluster.
    with importlib.import_module("dask").config.set(
            {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        local = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                             host="127.0.0.1", dashboard_address=None, silence_logs=40,
                             scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    try:
        client = Client(local)
        try:
            yield client
        finally:
            client.close()
    finally:
        local.close()


def run_chunks(fn: Callable[[C], R], chunks: Sequence[C], scheduler: str | None = None,
               workers: int | None = None, *, client: Any = None,
               on_done: ProgressHook | None = None) -> list[R]:
    """``[fn(c) for c in chunks]``, computed in this process or on Dask, in chunk order.

    ``fn`` and the chunks must be importable/picklable by a worker (a module-level function or a
    ``functools.partial`` of one; plain data). ``client`` reuses an open ``distributed.Client``
    (see :func:`cluster`) instead of ``scheduler``/``workers``. ``on_done(i)`` is called with the
    index of each chunk as it finishes (for a progress bar). An exception raised by ``fn`` on a worker is re-raised here.
    """
    if client is not None:
        if scheduler is not None or workers is not None:
            raise InputError("give a client or scheduler/workers, not both", field="client",
                             allowed="one of them")
        return _on_client(client, fn, chunks, on_done)
    _check_target(scheduler, workers)
    if scheduler is None and workers is None:
        out: list[R] = []
        for i, c in enumerate(chunks):
            out.append(fn(c))
            if on_done is not None:
                on_done(i)
        return out
    with cluster(scheduler, workers) as cl:
        return _on_client(cl, fn, chunks, on_done)


def _on_client(client: Any, fn: Callable[[C], R], chunks: Sequence[C],
               on_done: ProgressHook | None) -> list[R]:
    as_completed = _distributed().as_completed
    if not chunks:
        return []
    # pure=False: equal chunks are still separate tasks; results are re-ordered below.
    futures = client.map(fn, list(chunks), pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    results: list[Any] = [None] * len(futures)
    try:
        for fut in as_completed(futures):
            i = index[fut.key]
            results[i] = fut.result()
            if on_done is not None:
                on_done(i)
    finally:
        client.cancel(futures)
    return results


def probe(chunk: tuple[T, float]) -> T:
    """A do-nothing task: ``probe((value, seconds))`` sleeps ``seconds`` and returns ``value``.
    Used to measure Dask's per-task overhead (``benchmarks/cluster.py``) and to make chunks
    finish out of order (tests)."""
    value, seconds = chunk
    if seconds > 0:
        time.sleep(seconds)
    return value


def seed_ranges(first: int, n: int, size: int) -> list[range]:
    """Seeds ``first … first + n − 1`` cut into consecutive ranges of ``size`` (the last may be
    shorter). The cut depends only on the arguments, never on the number of workers."""
    for name, value, low in (("n", n, 0), ("size", size, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise InputError(f"{name} must be an integer >= {low}, got {value!r}", field=name,
                             allowed=f"integer >= {low}")
    if isinstance(first, bool) or not isinstance(first, int):
        raise InputError(f"first seed must be an integer, got {first!r}", field="seed",
                         allowed="integer")
    return [range(s, min(s + size, first + n)) for s in range(first, first + n, size)]


def worst(results: Sequence[R], key: Callable[[R], Any]) -> tuple[int, R]:
    """Index and value of the result with the largest ``key`` — the first such in chunk order, so
    a tie picks the same sub-box on one process and on a cluster."""
    if not results:
        raise InputError("no results to merge", field="results", allowed="at least one")
    best = 0
    for i in range(1, len(results)):
        if key(results[i]) > key(results[best]):
            best = i
    return best, results[best]
