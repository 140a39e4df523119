"""Region certificates on Dask: a fixed split of a box into sub-boxes, one task per sub-box, the
worst result reported (ties: the first sub-box in grid order).

The split is decided before any task runs (``splits`` per axis, exact rational cut points), so the
same region gives the same sub-boxes on one process and on a cluster. Refinement (splitting where a
bound is loose or a branch undecided) is the one region driver's business,
:func:`roscert.verify.branch_and_bound`; :func:`prove_region` is that driver with no refinement,
and region certificates that refine (e.g. :func:`roscert.robots.icreate.certify_region`) call it
with :func:`grid` cells and a :func:`~roscert.distributed.run_chunks` mapper. A sub-box the prover
rejects (e.g. one touching an excluded zone) must come back as a result saying so — it is
reported, never dropped. Results from workers are data: a kernel result
(:class:`~roscert.verify.Proved`) refuses to be pickled, so the coordinator proves again what it
certifies (as ``certify_region`` does).
"""

from __future__ import annotations

import contextlib
import functools
import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Generic, TypeVar

from roscert.distributed._run import cluster, run_chunks
from roscert.errors import InputError
from roscert.verify import Outcome, RegionBox, branch_and_bound

R = TypeVar("R")
Interval = tuple[Fraction, Fraction]
Box = tuple[Interval, ...]


def grid(box: Sequence[tuple[Fraction | int, Fraction | int]],
         splits: int | Sequence[int]) -> list[Box]:
    """``box`` (one ``(lo, hi)`` per axis, exact) cut into ``splits`` equal parts per axis (an int
    for every axis, or one per axis); sub-boxes in row-major order (last axis fastest). Adjacent
    sub-boxes share their boundary, so their union is exactly ``box``."""
    axes = [(Fraction(lo), Fraction(hi)) for lo, hi in box]
    if not axes:
        raise InputError("the region needs at least one axis", field="box", allowed="≥ 1 interval")
    for i, (lo, hi) in enumerate(axes):
        if not lo <= hi:
            raise InputError(f"axis {i}: lo {lo} > hi {hi}", field=f"box[{i}]",
                             allowed="lo <= hi")
    per = [splits] * len(axes) if isinstance(splits, int) else list(splits)
    if len(per) != len(axes) or any(isinstance(k, bool) or not isinstance(k, int) or k < 1
                                    for k in per):
        raise InputError(f"splits must be an integer >= 1 per axis, got {splits!r}",
                         field="splits", allowed=f"int >= 1 or {len(axes)} of them")
    cuts = [[(lo + (hi - lo) * Fraction(j, k), lo + (hi - lo) * Fraction(j + 1, k))
             for j in range(k)] for (lo, hi), k in zip(axes, per, strict=True)]
    return [tuple(c) for c in itertools.product(*cuts)]


@dataclass(frozen=True)
class RegionResult(Generic[R]):
    """Every sub-box with its result (grid order) and the worst one (``worst_index`` into both)."""

    boxes: list[Box]
    results: list[R]
    worst_index: int

    @property
    def worst_box(self) -> Box:
        return self.boxes[self.worst_index]

    @property
    def worst(self) -> R:
        return self.results[self.worst_index]


@dataclass(frozen=True)
class _Keyed(Generic[R]):
    """``prove`` as a branch-and-bound task: every sub-box is ``proved`` with value ``key``
    (a picklable module-level wrapper, for Dask)."""

    prove: Callable[[Box], R]
    key: Callable[[R], Any]

    def __call__(self, box: RegionBox) -> Outcome[R]:
        result = self.prove(box.bounds)
        return Outcome("proved", value=self.key(result), payload=result)


def prove_region(prove: Callable[[Box], R], box: Sequence[tuple[Fraction | int, Fraction | int]],
                 splits: int | Sequence[int], *, key: Callable[[R], Any],
                 scheduler: str | None = None, workers: int | None = None, client: Any = None,
                 on_done: Callable[[int], None] | None = None) -> RegionResult[R]:
    """``prove(sub_box)`` on every sub-box of :func:`grid` (in-process or on Dask) and the worst
    by ``key`` (the largest key; e.g. the width of the proved bound). ``on_done(1)`` per sub-box."""
    boxes = grid(box, splits)
    last = [0]

    def progress(done: int, _total: int) -> None:
        if on_done is not None:
            for _ in range(done - last[0]):
                on_done(1)
        last[0] = done

    if client is not None and (scheduler is not None or workers is not None):
        raise InputError("give a client or scheduler/workers, not both", field="client",
                         allowed="one of them")
    target = cluster(scheduler, workers) if client is None else contextlib.nullcontext(client)
    with target as cl:
        search = branch_and_bound(_Keyed(prove, key), [RegionBox(b) for b in boxes],
                                  budget=len(boxes), probe=False,
                                  run=functools.partial(run_chunks, client=cl),
                                  on_progress=progress)
    results: list[R] = [o.payload for _, o in search.leaves]  # type: ignore[misc]
    wi = search.worst_index
    if wi is None:   # every sub-box is "proved" by _Keyed, so only an empty grid gets here
        raise InputError("no sub-boxes", field="box", allowed="a non-empty region")
    return RegionResult(boxes, results, wi)
