"""Campaigns cut into seed-determined chunks, so that 1 process and N Dask workers agree.

* :func:`map_seed_ranges` — any per-seed campaign ``fn(range) -> [result per seed]``.
* :func:`simulate_many_chunked` — discrete-event executions of a CPS, one per seed
  (``roscert.sim.simulate_many``), chunked by seed ranges.
* :func:`unicycle_campaign_chunked` — the vectorised unicycle campaign
  (``roscert.sim.unicycle_campaign``) in chunks of ``chunk_size`` runs; chunk ``k`` draws from the
  ``k``-th child of ``numpy.random.SeedSequence(seed)``. The campaign is defined by
  ``(seed, n, chunk_size)``: the same triple gives the same runs in one process or on a cluster.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

from roscert.distributed._run import run_chunks, seed_ranges
from roscert.errors import InputError

T = TypeVar("T")

DEFAULT_CHUNK = 2048
"""Runs per chunk of a vectorised campaign: large enough that numpy dominates the per-task
overhead of Dask (a few ms), small enough to spread 10^5 runs over a few workers."""


def map_seed_ranges(fn: Callable[[range], Sequence[T]], first_seed: int, n: int, *,
                    chunk_size: int, scheduler: str | None = None, workers: int | None = None,
                    client: Any = None, on_done: Callable[[int], None] | None = None) -> list[T]:
    """``fn(seeds)`` over the seeds ``first_seed … first_seed + n − 1`` cut into ranges of
    ``chunk_size``, each returning one result per seed; the results concatenated in seed order.
    ``on_done(k)`` is told each finished chunk's number of runs ``k``."""
    chunks = seed_ranges(first_seed, n, chunk_size)
    hook = None if on_done is None else (lambda i: on_done(len(chunks[i])))
    parts = run_chunks(fn, chunks, scheduler, workers, client=client, on_done=hook)
    out = [x for part in parts for x in part]
    if len(out) != n:
        raise InputError(f"a chunk function returned {len(out)} results for {n} seeds",
                         field="fn", allowed="one result per seed")
    return out


def simulate_many_chunked(cps: Any, plant: str, first_seed: int, n: int, *, chunk_size: int = 8,
                          scheduler: str | None = None, workers: int | None = None,
                          client: Any = None,
                          on_done: Callable[[int], None] | None = None) -> list[Any]:
    """``roscert.sim.simulate_many(cps, plant, range(first_seed, first_seed + n))`` in chunks of
    ``chunk_size`` seeds (see :func:`map_seed_ranges`); executions in seed order."""
    from roscert.sim import simulate_many

    return map_seed_ranges(functools.partial(simulate_many, cps, plant), first_seed, n,
                           chunk_size=chunk_size, scheduler=scheduler, workers=workers,
                           client=client, on_done=on_done)


def chunk_seeds(seed: int, n: int, chunk_size: int) -> list[tuple[int, int]]:
    """``(runs, seed)`` of each chunk of a vectorised campaign of ``n`` runs: chunk ``k`` gets an
    integer seed drawn from the ``k``-th child of ``SeedSequence(seed)``."""
    import numpy as np

    ranges = seed_ranges(0, n, chunk_size)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}", field="seed",
                         allowed="integer >= 0")
    children = np.random.SeedSequence(seed).spawn(len(ranges))
    return [(len(r), int(ch.generate_state(1, np.uint64)[0])) for r, ch in zip(ranges, children,
                                                                                strict=True)]


def unicycle_campaign_chunked(commands: Sequence[tuple[float, float]],
                              times: Sequence[tuple[float, float]], reac_time: float,
                              eps: Sequence[tuple[float, float]], n: int, t_end: float, *,
                              strategy: str = "adversarial", seed: int = 0,
                              chunk_size: int = DEFAULT_CHUNK,
                              directions: tuple[int, int] | None = None,
                              initial_eps: tuple[float, float] = (0.0, 0.0),
                              scheduler: str | None = None, workers: int | None = None,
                              client: Any = None, on_done: Callable[[int], None] | None = None) -> Any:
    """The vectorised unicycle campaign of ``n`` runs (arguments as
    ``roscert.sim.unicycle_campaign``: metres, seconds, radians) cut into chunks of
    ``chunk_size`` runs, each on a worker; returns one ``CampaignResult`` with the chunks' runs
    concatenated in chunk order. ``on_done(k)`` is told each finished chunk's number of runs
    ``k``."""
    import numpy as np

    from roscert.sim import CampaignResult, unicycle_campaign

    plan = chunk_seeds(seed, n, chunk_size)
    task = functools.partial(_unicycle_chunk, unicycle_campaign, tuple(commands), tuple(times),
                             reac_time, tuple(eps), t_end, strategy, directions, initial_eps)
    hook = None if on_done is None else (lambda i: on_done(plan[i][0]))
    parts = run_chunks(task, plan, scheduler, workers, client=client, on_done=hook)
    return CampaignResult(np.concatenate([p.x for p in parts]),
                          np.concatenate([p.y for p in parts]),
                          np.concatenate([p.theta for p in parts]), strategy)


def _unicycle_chunk(campaign: Any, commands: Any, times: Any, reac_time: float, eps: Any,
                    t_end: float, strategy: str, directions: Any, initial_eps: Any,
                    chunk: tuple[int, int]) -> Any:
    runs, seed = chunk
    return campaign(commands, times, reac_time, eps, runs, t_end, strategy=strategy, seed=seed,
                    directions=directions, initial_eps=initial_eps)
