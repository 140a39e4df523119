"""Branch-and-bound over boxes of inputs (region certificates, design §3a last bullet).

One driver for every region certificate: each sub-box is a task ``evaluate(box) -> Outcome``
(for the iCreate: run the program on balls, prove reachability with the kernel, bound the error
against the box of targets), and the driver decides what to split next. Tasks are run in rounds
through a :data:`Mapper` — in-process by default, or ``roscert.distributed.run_chunks`` on a Dask
cluster — and the choice of the next round depends only on the results so far, never on where or
in which order tasks ran, so a cluster gives exactly the in-process result.

Not trusted: every proved outcome carries its own kernel result (e.g. a
:class:`~roscert.verify.Proved` ``TargetError``); the region's bound is the maximum of their
values over the final leaves, and a wrong choice here can only make it looser or leave boxes
unproved (reported), never make a leaf's claim false. What must hold, and is tested, is that the
leaves partition the region: a split replaces a box by two boxes whose union is exactly it
(:meth:`RegionBox.split`; the lower part is open at the cut when the program's branch puts the
cut with the upper part).

Rounds. After the initial boxes are evaluated, each round

1. probes the centre of the worst proved leaf (largest ``value``, first in leaf order on ties):
   the same ``evaluate`` on the one-point box, the best any refinement could prove there. The
   largest probe so far is the *reference* ``L``;
2. splits, at most ``batch`` per round, in this order: leaves whose evaluation asked for a split
   (a branch the balls could not decide), excluded or failed leaves marked ``refine`` while
   wider than ``min_width`` (to shrink what is reported), then proved leaves with
   ``value > L + tolerance`` while wider than ``min_width``, largest value first;
3. evaluates the new boxes.

It stops when nothing is left to split (``converged`` if the worst value is within
``tolerance`` of ``L``, else ``min_width``) or when the next round would exceed ``budget``
evaluations (``budget``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Generic, Protocol, TypeVar

from roscert.errors import InputError

__all__ = ["KINDS", "Mapper", "Outcome", "RegionBox", "Search", "branch_and_bound",
           "local_map"]

P = TypeVar("P")
B = TypeVar("B")
R = TypeVar("R")

Interval = tuple[Fraction, Fraction]

KINDS = ("proved", "split", "excluded", "failed")
"""What an evaluation can say about a box: its bound is ``proved``; it must be ``split`` (a branch
of the program is undecided on it); it touches an ``excluded`` zone (reported, never dropped);
the proof ``failed`` (reported; the region is then not proved)."""


@dataclass(frozen=True)
class RegionBox:
    """An axis-aligned box of exact rationals, one ``(lo, hi)`` per axis (``lo ≤ hi``; ``lo = hi``
    is a point on that axis). ``hi_open[i]``: the upper end of axis ``i`` is excluded (the box
    below a cut whose points belong to the box above it)."""

    bounds: tuple[Interval, ...]
    hi_open: tuple[bool, ...] = ()

    def __post_init__(self) -> None:
        bounds = tuple((Fraction(lo), Fraction(hi)) for lo, hi in self.bounds)
        if not bounds:
            raise InputError("a box needs at least one axis", field="box", allowed="≥ 1 axis")
        for i, (lo, hi) in enumerate(bounds):
            if lo > hi:
                raise InputError(f"axis {i}: lo {lo} > hi {hi}", field=f"box[{i}]",
                                 allowed="lo <= hi")
        opened = tuple(self.hi_open) if self.hi_open else (False,) * len(bounds)
        if len(opened) != len(bounds):
            raise InputError("hi_open needs one flag per axis", field="hi_open",
                             allowed=f"{len(bounds)} booleans")
        if any(o and lo == hi for o, (lo, hi) in zip(opened, bounds, strict=True)):
            raise InputError("an axis open at its upper end cannot be a single point",
                             field="hi_open", allowed="lo < hi on open axes")
        object.__setattr__(self, "bounds", bounds)
        object.__setattr__(self, "hi_open", opened)

    def width(self, axis: int) -> Fraction:
        lo, hi = self.bounds[axis]
        return hi - lo

    @property
    def max_width(self) -> Fraction:
        return max(hi - lo for lo, hi in self.bounds)

    def centre(self) -> RegionBox:
        """The one-point box at the centre (inside the box even when a side is open)."""
        return RegionBox(tuple(((lo + hi) / 2, (lo + hi) / 2) for lo, hi in self.bounds))

    def split(self, axis: int, at: Fraction) -> tuple[RegionBox, RegionBox]:
        """The parts ``lo ≤ v < at`` (open at ``at``) and ``at ≤ v ≤ hi`` of axis ``axis``: their
        union is exactly this box and they do not overlap. ``at`` may equal a closed ``hi``
        (the upper part is then the face ``v = hi``)."""
        lo, hi = self.bounds[axis]
        if not (lo < at < hi or (at == hi and not self.hi_open[axis] and lo < hi)):
            raise InputError(f"cannot split axis {axis} of [{lo}, {hi}] at {at}", field="at",
                             allowed="lo < at < hi, or at = hi on a closed axis")
        b, o = list(self.bounds), list(self.hi_open)
        lower_b, lower_o = b.copy(), o.copy()
        lower_b[axis], lower_o[axis] = (lo, at), True
        b[axis] = (at, hi)
        return RegionBox(tuple(lower_b), tuple(lower_o)), RegionBox(tuple(b), tuple(o))

    def bisect(self) -> tuple[RegionBox, RegionBox]:
        """Split the widest axis (the first on ties) at its midpoint."""
        axis = max(range(len(self.bounds)), key=lambda i: (self.width(i), -i))
        lo, hi = self.bounds[axis]
        return self.split(axis, (lo + hi) / 2)


@dataclass(frozen=True)
class Outcome(Generic[P]):
    """What ``evaluate`` found for one box (:data:`KINDS`).

    * ``value`` — for ``proved``: the proved bound (larger is worse; any ordered type);
    * ``payload`` — the problem's result (e.g. the kernel proof), kept with the leaf;
    * ``reason`` — for the other kinds, what happened (shown in reports);
    * ``refine`` — for ``excluded``/``failed``: whether splitting may shrink the unproved part;
    * ``split_at`` — for ``split``: ``(axis, point)`` where the program branches (see
      :meth:`RegionBox.split`), or ``None`` to bisect.
    """

    kind: str
    value: Any = None
    payload: P | None = None
    reason: str = ""
    refine: bool = False
    split_at: tuple[int, Fraction] | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"unknown outcome kind {self.kind!r}", field="kind",
                             allowed=", ".join(KINDS))
        if self.kind == "proved" and self.value is None:
            raise InputError("a proved outcome needs a value", field="value",
                             allowed="the proved bound")


class Mapper(Protocol):
    """Runs ``[fn(item) for item in items]`` (anywhere) and returns the results in item order,
    calling ``on_done(i)`` as item ``i`` finishes (``roscert.distributed.run_chunks`` with a
    client has this shape)."""

    def __call__(self, fn: Callable[[B], R], items: Sequence[B], *,
                 on_done: Callable[[int], None] | None = None) -> list[R]: ...


def local_map(fn: Callable[[B], R], items: Sequence[B], *,
              on_done: Callable[[int], None] | None = None) -> list[R]:
    """The in-process :data:`Mapper`."""
    out = []
    for i, item in enumerate(items):
        out.append(fn(item))
        if on_done is not None:
            on_done(i)
    return out


@dataclass(frozen=True)
class Search(Generic[P]):
    """The result of :func:`branch_and_bound`: the final ``leaves`` (a partition of the
    initial boxes) with their outcomes, the index of the worst proved leaf (``None`` if none),
    the best ``reference`` probe (centre box, outcome), the number of ``evaluations`` (probes
    included), ``rounds`` and why it stopped (``status``: ``converged``, ``min_width``,
    ``budget``)."""

    leaves: tuple[tuple[RegionBox, Outcome[P]], ...]
    worst_index: int | None
    reference: tuple[RegionBox, Outcome[P]] | None
    evaluations: int
    rounds: int
    status: str
    tolerance: Any = None
    probes: tuple[tuple[RegionBox, Outcome[P]], ...] = field(default=())

    def of_kind(self, kind: str) -> list[tuple[RegionBox, Outcome[P]]]:
        return [leaf for leaf in self.leaves if leaf[1].kind == kind]

    @property
    def worst(self) -> tuple[RegionBox, Outcome[P]] | None:
        return None if self.worst_index is None else self.leaves[self.worst_index]


def _worst(leaves: Sequence[tuple[RegionBox, Outcome[P]]]) -> int | None:
    best: int | None = None
    for i, (_, o) in enumerate(leaves):
        if o.kind == "proved" and (best is None or o.value > leaves[best][1].value):
            best = i
    return best


def branch_and_bound(evaluate: Callable[[RegionBox], Outcome[P]], initial: Sequence[RegionBox],
                     *, tolerance: Any = None, budget: int = 1000, batch: int = 32,
                     min_width: Fraction = Fraction(0), probe: bool = True,
                     run: Mapper = local_map,
                     on_progress: Callable[[int, int], None] | None = None) -> Search[P]:
    """Evaluate ``initial`` and refine as described in the module notes.

    ``tolerance`` — stop refining a proved leaf once its value is within this of the reference
    (``None``: never refine proved leaves); ``budget`` — most evaluations in total;
    ``batch`` — most splits per round (fixed, so the rounds do not depend on the workers);
    ``min_width`` — never split a box whose widest axis is at most this; ``probe`` — compute the
    reference; ``run`` — where tasks run; ``on_progress(done, total)`` — evaluations finished and
    scheduled so far."""
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < len(initial):
        raise InputError(f"budget must be an integer >= the {len(initial)} initial boxes, got "
                         f"{budget!r}", field="budget", allowed=f"integer >= {len(initial)}")
    if isinstance(batch, bool) or not isinstance(batch, int) or batch < 1:
        raise InputError(f"batch must be an integer >= 1, got {batch!r}", field="batch",
                         allowed="integer >= 1")
    done = 0
    scheduled = 0

    def evaluate_all(boxes: Sequence[RegionBox]) -> list[Outcome[P]]:
        nonlocal done, scheduled
        scheduled += len(boxes)
        if on_progress is not None:
            on_progress(done, scheduled)

        def tick(_i: int) -> None:
            nonlocal done
            done += 1
            if on_progress is not None:
                on_progress(done, scheduled)

        return run(evaluate, list(boxes), on_done=tick)

    leaves = list(zip(initial, evaluate_all(initial), strict=True))
    reference: tuple[RegionBox, Outcome[P]] | None = None
    probes: list[tuple[RegionBox, Outcome[P]]] = []
    probed: set[RegionBox] = set()
    rounds = 0
    status = "converged"
    while True:
        wi = _worst(leaves)
        probe_box = None
        if probe and wi is not None:
            c = leaves[wi][0].centre()
            if c not in probed:
                probe_box = c
        threshold = None if (reference is None or tolerance is None) else (
            reference[1].value + tolerance)
        must = [i for i, (b, o) in enumerate(leaves) if o.kind == "split" and (
            (o.split_at is not None and _can_split(b, o.split_at)) or b.max_width > min_width)]
        side = [i for i, (b, o) in enumerate(leaves)
                if o.kind in ("excluded", "failed") and o.refine and b.max_width > min_width]
        loose = [i for i, (b, o) in enumerate(leaves)
                 if o.kind == "proved" and threshold is not None and o.value > threshold
                 and b.max_width > min_width]
        loose.sort(key=lambda i: leaves[i][1].value, reverse=True)   # stable: ties keep order
        chosen = (must + side + loose)[:batch]
        if not chosen and probe_box is None:
            if wi is not None and threshold is not None and leaves[wi][1].value > threshold:
                status = "min_width"
            break
        room = budget - scheduled - (probe_box is not None)
        if room < 2 * len(chosen):
            chosen = chosen[:max(0, room) // 2]
            if not chosen:
                status = "budget"
                break
        rounds += 1
        kids: dict[int, tuple[RegionBox, RegionBox]] = {}
        for i in chosen:
            box, o = leaves[i]
            at = o.split_at if o.kind == "split" else None
            kids[i] = box.split(*at) if at is not None and _can_split(box, at) else box.bisect()
        tasks = [b for i in chosen for b in kids[i]]
        if probe_box is not None:
            tasks.append(probe_box)
            probed.add(probe_box)
        outs = evaluate_all(tasks)
        if probe_box is not None:
            po = outs.pop()
            probes.append((probe_box, po))
            if po.kind == "proved" and (reference is None or po.value > reference[1].value):
                reference = (probe_box, po)
        done_kids = {i: (outs[2 * j], outs[2 * j + 1]) for j, i in enumerate(chosen)}
        new: list[tuple[RegionBox, Outcome[P]]] = []
        for i, leaf in enumerate(leaves):
            if i in kids:   # children take the parent's place in leaf order
                new.append((kids[i][0], done_kids[i][0]))
                new.append((kids[i][1], done_kids[i][1]))
            else:
                new.append(leaf)
        leaves = new
    return Search(tuple(leaves), _worst(leaves), reference, scheduled, rounds, status, tolerance,
                  tuple(probes))


def _can_split(box: RegionBox, at: tuple[int, Fraction]) -> bool:
    axis, point = at
    if not 0 <= axis < len(box.bounds):
        return False
    lo, hi = box.bounds[axis]
    return lo < point < hi or (point == hi and not box.hi_open[axis] and lo < hi)
