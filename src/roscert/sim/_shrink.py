"""Shrinking counterexamples, Hypothesis-style: from a failing run (or any failing sequence of
choices), find a smaller one that still fails — fewest events and entries first, then the
simplest times (small denominators, close to a preferred value).

Two inputs are understood:

* a :class:`Schedule` — the recorded time choices of a simulated run (``(kind, key) → time``)
  replayed over a deterministic base plant; ``still_fails`` gets the replayed
  :class:`~roscert.cps.Execution`. Deleting an entry reverts that choice to the base plant;
  a time is only replaced by a simpler one inside the interval the simulator offered for it;
* any sequence (a *choice sequence* such as the train generator's ``choices``, a list of
  ``ExternalSend``\\ s, tuples): items are deleted, and the rational leaves of each item
  (``Fraction``/``int``, also inside tuples and frozen dataclasses) simplified; equal leaves of
  one item are changed together (a point window ``[t, t]`` stays a point). ``still_fails`` gets
  the candidate sequence (same type as the input).

The order a candidate must improve on is shortlex: ``size`` (e.g. events of the run), number of
items, then the leaves' simplicity ``(denominator, |v − toward|)``. Every accepted step is
strictly smaller, so shrinking terminates; ``budget`` bounds the calls to ``still_fails``.
A candidate that raises a :class:`~roscert.errors.RoscertError` (an inadmissible run, an invalid
item) does not fail in the sense asked and is skipped.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Generic, TypeVar

from roscert.cps import CPS, Execution
from roscert.errors import InputError, RoscertError
from roscert.sim._engine import Simulator
from roscert.sim._plants import Choice, DecisionKey, NominalPlant, Plant, SchedulePlant

Q = Fraction
T = TypeVar("T")
_Path = tuple[Any, ...]


# -- simplest rationals -----------------------------------------------------------------------
def simplest_between(lo: Fraction, hi: Fraction) -> Fraction:
    """The rational with the smallest denominator (then the smallest ``|numerator|``) in the
    closed interval ``[lo, hi]`` (Stern–Brocot / continued fractions, exact)."""
    if lo > hi:
        raise InputError(f"empty interval [{lo}, {hi}]", field="lo, hi", allowed="lo <= hi")
    if lo <= 0 <= hi:
        return Q(0)
    if hi < 0:
        return -simplest_between(-hi, -lo)
    fl = lo.numerator // lo.denominator
    if Q(fl) == lo:
        return Q(fl)
    if fl + 1 <= hi:
        return Q(fl + 1)
    # lo, hi in (fl, fl + 1): recurse on the reciprocals of the fractional parts
    inner = simplest_between(1 / (hi - fl), 1 / (lo - fl))
    return fl + 1 / inner


def _simplest_in(c: Choice | None, lo: Fraction, hi: Fraction) -> Fraction | None:
    """The simplest rational in ``[lo, hi]`` admitted by ``c`` (open ends respected)."""
    if c is not None:
        lo, hi = max(lo, c.lo), min(hi, c.hi)
    if lo > hi:
        return None
    s = simplest_between(lo, hi)
    if c is None or c.admits(s):
        return s
    # an open end was hit: try just inside it
    for a, b in ((lo, (lo + hi) / 2), ((lo + hi) / 2, hi)):
        if a < b:
            s = simplest_between(a + (b - a) / 1024, b - (b - a) / 1024)
            if c.admits(s):
                return s
    return None


def _complexity(v: Fraction, toward: Fraction) -> tuple[int, Fraction]:
    return (v.denominator, abs(v - toward))


def _candidates(v: Fraction, toward: Fraction, c: Choice | None) -> list[Fraction]:
    """Simpler replacements for ``v``, simplest first: the preferred value, the simplest point
    of shrinking intervals between it and ``v``, then ``v``'s own simplest neighbourhoods (fewer
    digits, same place)."""
    out: list[Fraction] = []
    d = v - toward
    for frac in (Q(0), Q(1, 2), Q(3, 4), Q(7, 8), Q(15, 16)):
        a, b = sorted((toward + d * frac, v))
        if frac == 0:
            a = b = toward
        s = _simplest_in(c, a, b)
        if s is not None:
            out.append(s)
    width = abs(d) if d != 0 else Q(1)
    for k in (2, 8, 64, 1024):
        s = _simplest_in(c, v - width / k, v + width / k)
        if s is not None:
            out.append(s)
    cur = _complexity(v, toward)
    uniq: list[Fraction] = []
    for s in out:
        if s not in uniq and _complexity(s, toward) < cur:
            uniq.append(s)
    uniq.sort(key=lambda s: _complexity(s, toward))
    return uniq


# -- leaves of items --------------------------------------------------------------------------
def _leaves(item: Any, path: _Path = ()) -> list[tuple[_Path, Fraction]]:
    if isinstance(item, bool):
        return []
    if isinstance(item, Fraction | int):
        return [(path, Q(item))]
    if isinstance(item, tuple):
        return [lf for i, x in enumerate(item) for lf in _leaves(x, (*path, i))]
    if dataclasses.is_dataclass(item) and not isinstance(item, type):
        return [lf for f in dataclasses.fields(item) if f.init
                for lf in _leaves(getattr(item, f.name), (*path, f.name))]
    return []


def _set(item: Any, path: _Path, value: Fraction) -> Any:
    if not path:
        return value if isinstance(item, Fraction) or value.denominator != 1 else \
            type(item)(value.numerator)
    head, rest = path[0], path[1:]
    if isinstance(item, tuple):
        parts = list(item)
        parts[head] = _set(parts[head], rest, value)
        return type(item)(parts) if type(item) is tuple else type(item)(*parts)
    return dataclasses.replace(item, **{head: _set(getattr(item, head), rest, value)})


@dataclass
class ShrinkResult(Generic[T]):
    """The smallest failing ``value`` found, the ``calls`` of ``still_fails`` spent, the
    accepted ``steps``, and the size key ``(size, items, complexity…)`` before and after."""

    value: T
    calls: int
    steps: int
    initial_key: tuple[Any, ...]
    final_key: tuple[Any, ...]
    execution: Execution | None = None


@dataclass
class _Shrinker:
    items: list[Any]
    test: Callable[[list[Any]], tuple[bool, int, Any]]   # (fails?, size, what it produced)
    bounds: Callable[[int, Any, Any], Choice | None]      # (index, item, produced)
    toward: Fraction
    budget: int
    leaf_filter: Callable[[_Path], bool] = field(default=lambda p: True)
    calls: int = 0
    steps: int = 0
    size: int = 0
    produced: Any = None

    def key(self, items: list[Any], size: int) -> tuple[Any, ...]:
        cx = sorted((_complexity(v, self.toward) for it in items for p, v in _leaves(it)
                     if self.leaf_filter(p)), reverse=True)
        return (size, len(items), tuple(cx))

    def attempt(self, cand: list[Any]) -> bool:
        if self.calls >= self.budget:
            return False
        self.calls += 1
        try:
            fails, size, produced = self.test(cand)
        except RoscertError:
            return False
        if fails and self.key(cand, size) < self.key(self.items, self.size):
            self.items, self.size, self.produced = cand, size, produced
            self.steps += 1
            return True
        return False

    def truncate_pass(self) -> bool:
        """Shortest failing prefix by bisection (a choice sequence's tail often only pads)."""
        changed = False
        lo, hi = 0, len(self.items)   # hi: a known failing length
        while lo < hi and self.calls < self.budget:
            mid = (lo + hi) // 2
            if self.attempt(self.items[:mid]):
                changed, hi = True, mid
            else:
                lo = mid + 1
        return changed

    def delete_pass(self) -> bool:
        changed = False
        for width in (8, 4, 2, 1):
            i = len(self.items) - width
            while i >= 0 and self.calls < self.budget:
                if self.attempt(self.items[:i] + self.items[i + width:]):
                    changed = True
                i -= 1
        return changed

    def simplify_pass(self) -> bool:
        changed = False
        i = 0
        while i < len(self.items) and self.calls < self.budget:
            item = self.items[i]
            leaves = [(p, v) for p, v in _leaves(item) if self.leaf_filter(p)]
            groups: dict[Fraction, list[_Path]] = {}
            for p, v in leaves:
                groups.setdefault(v, []).append(p)
            for v, paths in groups.items():
                c = self.bounds(i, item, self.produced)
                for s in _candidates(v, self.toward, c):
                    try:
                        new = item
                        for p in paths:
                            new = _set(new, p, s)
                    except RoscertError:
                        continue
                    if self.attempt(self.items[:i] + [new] + self.items[i + 1:]):
                        changed = True
                        break
                item = self.items[i] if i < len(self.items) else item
            i += 1
        return changed

    def run(self) -> None:
        self.truncate_pass()
        while self.calls < self.budget:
            a = self.delete_pass()
            b = self.simplify_pass()
            if not (a or b):
                return


# -- schedules of simulated runs --------------------------------------------------------------
@dataclass(frozen=True)
class Schedule:
    """A simulated run as data: the ``cps``, the time choices ``entries`` (``((kind, key),
    time)`` in decision order) and the deterministic ``base`` plant that decides everything
    else (signals included); ``until``/``horizon`` as for :class:`~roscert.sim.Simulator`.
    :meth:`replay` reproduces the run; :meth:`of` records one."""

    cps: CPS
    entries: tuple[tuple[tuple[str, DecisionKey], Fraction], ...]
    base: Callable[[], Plant] = NominalPlant
    until: Fraction | None = None
    horizon: Fraction | None = None

    @staticmethod
    def of(cps: CPS, plant: Plant, *, until: Fraction | None = None,
           horizon: Fraction | None = None, base: Callable[[], Plant] = NominalPlant
           ) -> tuple[Schedule, Execution]:
        """Run ``cps`` with ``plant`` and record its time choices as a schedule over ``base``
        (signals then come from ``base``: use a ``plant`` whose signals do not matter, or
        shrink with the same kind of base)."""
        rec = SchedulePlant(plant)
        ex = Simulator(cps, rec, until=until, horizon=horizon).run()
        entries = tuple((k, c.value) for k, c in rec.record.items())
        return Schedule(cps, entries, base, until, horizon), ex

    def replay(self) -> tuple[Execution, SchedulePlant]:
        """The execution this schedule produces, and the plant (its ``record`` holds the
        interval each choice was made from)."""
        plant = SchedulePlant(self.base(), dict(self.entries))
        ex = Simulator(self.cps, plant, until=self.until, horizon=self.horizon).run()
        return ex, plant


def shrink(value: Any, still_fails: Callable[[Any], bool], *, budget: int = 2000,
           toward: Fraction | int = 0, size: Callable[[Any], int] | None = None
           ) -> ShrinkResult[Any]:
    """Shrink a failing :class:`Schedule` or sequence (see the module doc) while
    ``still_fails`` holds; ``toward`` is the preferred value of a leaf (e.g. ``1/2`` for a
    choice sequence whose missing entries mean ``1/2``); ``size`` ranks candidates first (e.g.
    the number of events a choice sequence produces). Raises :class:`InputError` if the input
    does not fail to begin with."""
    tw = Q(toward)
    if isinstance(value, Schedule):
        return _shrink_schedule(value, still_fails, budget, tw)
    if not isinstance(value, Sequence) or isinstance(value, str | bytes):
        raise InputError(f"cannot shrink a {type(value).__name__}", field="value",
                         allowed="a Schedule or a sequence")
    make = type(value) if isinstance(value, tuple | list) else list

    def rebuild(items: list[Any]) -> Any:
        return make(items)

    def test(items: list[Any]) -> tuple[bool, int, Any]:
        cand = rebuild(items)
        return still_fails(cand), (size(cand) if size is not None else 0), None

    items = list(value)
    ok, sz, _ = test(items)
    if not ok:
        raise InputError("the value to shrink does not fail", field="value",
                         allowed="a value with still_fails(value) true")
    sh = _Shrinker(items, test, lambda i, it, produced: None, tw, budget, size=sz)
    k0 = sh.key(items, sz)
    sh.run()
    return ShrinkResult(rebuild(sh.items), sh.calls, sh.steps, k0, sh.key(sh.items, sh.size))


def _shrink_schedule(sched: Schedule, still_fails: Callable[[Execution], bool], budget: int,
                     toward: Fraction) -> ShrinkResult[Any]:
    def test(items: list[Any]) -> tuple[bool, int, Any]:
        cand = dataclasses.replace(sched, entries=tuple(items))
        ex, plant = cand.replay()
        return still_fails(ex), len(ex.trace), (ex, plant.record)

    items = list(sched.entries)
    ok, sz, produced = test(items)
    if not ok:
        raise InputError("the schedule to shrink does not fail", field="schedule",
                         allowed="a schedule whose replay has still_fails true")

    def bounds(i: int, item: Any, produced: Any) -> Choice | None:
        # the interval the simulator offered for this decision in the current run
        return None if produced is None else produced[1].get(item[0])

    # only the time of an entry is a leaf (its key holds indices, not quantities)
    sh = _Shrinker(items, test, bounds, toward, budget, leaf_filter=lambda p: p[:1] == (1,),
                   size=sz, produced=produced)
    k0 = sh.key(items, sz)
    sh.run()
    final = dataclasses.replace(sched, entries=tuple(sh.items))
    return ShrinkResult(final, sh.calls, sh.steps, k0, sh.key(sh.items, sh.size), sh.produced[0])
