"""A falsifier driven by the proof (design §3: the refuting half of a certificate).

When a proof does not establish a property, the reachability that failed already says where the
bad runs are: at the corners of the envelopes it integrated (every delay and send time at an
end of its interval, every velocity at an edge of its band, held as long as the reaction time
allows). :func:`falsify` therefore starts from **seeds** the caller derives from the proof — each
an :class:`Objective` (timing and signal directions) with a grid fine enough that "one step
inside an open end" loses less than the proof's margin — then optimises locally from the best of
them (:func:`roscert.sim.search_extreme`: flip one recorded decision at a time). Every run is
simulated by the one simulator and replayed through ``CPS.check``; only a run that passes it and
breaks the property counts. Runs the specs leave no room for (:class:`InfeasibleRun`) are counted
and reported, never raised: a campaign whose every run is infeasible is an outcome.

Nothing here is trusted; the caller shrinks what it finds (:func:`roscert.sim.shrink`).
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from roscert.cps import CPS, Execution
from roscert.errors import InputError
from roscert.sim._engine import InfeasibleRun, Simulator
from roscert.sim._plants import AdversarialPlant, DecisionKey, Objective
from roscert.sim._search import search_extreme


@dataclass(frozen=True)
class Seed:
    """One starting corner: the plant's ``objective``, its time grid ``resolution`` (steps per
    interval; an open end is approached to one step) and ``jump_resolution`` (a switch lasts
    ``reactionTime / jump_resolution``), and the plant's random ``seed`` for choices the objective
    leaves open. ``name`` says which worst case of the proof it realises."""

    name: str
    objective: Objective
    resolution: int = 1000
    jump_resolution: int = 1000
    seed: int = 0

    def plant(self, overrides: dict[DecisionKey, int] | None = None) -> AdversarialPlant:
        """The adversarial plant of this seed (with ``overrides`` replacing the objective's)."""
        o = self.objective
        if overrides is not None:
            o = Objective(o.signals, o.timing, overrides)
        return AdversarialPlant(o, seed=self.seed, resolution=self.resolution,
                                jump_resolution=self.jump_resolution)


def corner_seeds(cps: CPS, *, limit: int = 48, resolution: int = 1000) -> list[Seed]:
    """The corners of a CPS's envelopes as seeds, for a proof that bounds every behaviour the
    specs allow (the reachability's tubes are hulls of exactly these): all timing late, all
    early, then random corners, each with every combination of the actuated signals' band edges
    (``v + ε`` or ``v − ε`` per model signal, held past the band as long as ``reacTime`` allows);
    at most ``limit`` seeds (signal combinations are cycled through when there are more)."""
    from roscert.cps import DeviceAgent

    signals = sorted({m for a in cps.agents.values() if isinstance(a, DeviceAgent)
                      for m in a.drives.values()})
    combos = [dict(zip(signals, bits, strict=True))
              for bits in itertools.product((1, -1), repeat=len(signals))] or [{}]
    out: list[Seed] = []
    for timing in (1, -1, 0):
        for c in combos:
            name = ", ".join(f"{k} {'+' if v > 0 else '-'}" for k, v in c.items()) or "no signal"
            out.append(Seed(f"timing {('late', 'early', 'random')[(1, -1, 0).index(timing)]}, "
                            f"{name}", Objective(c, timing), resolution, resolution))
    if len(out) > limit:
        # keep the pure late/early corners first, then an even spread of the rest
        step = len(out) / limit
        out = [out[int(i * step)] for i in range(limit)]
    return out


def resolution_for(width: Fraction, margin: Fraction, floor: int = 1000) -> int:
    """A grid fine enough that losing ``width / resolution`` (the sum, over a run's open-ended
    choices, of their interval widths times the rate they act at) costs at most a quarter of
    ``margin`` (the amount by which the proof's bound exceeds the property's limit); at least
    ``floor``. ``margin <= 0`` gives ``floor``."""
    if margin <= 0 or width <= 0:
        return floor
    return max(floor, math.ceil(4 * width / margin))


@dataclass
class FalsifyResult:
    """What :func:`falsify` found: ``execution`` — a run that passes ``CPS.check`` and breaks the
    property (``None`` if none was found); ``seed``/``overrides`` replay it
    (``seed.plant(overrides)``); ``worst``/``worst_value`` — the admissible run closest to
    breaking it (the smallest margin found, for an ``unknown``'s gap); ``evaluations``
    simulations were run, ``infeasible`` of them had no admissible time for some event
    (``notes`` says why, once per distinct reason); ``seconds`` of wall time."""

    execution: Execution | None
    seed: Seed | None
    overrides: dict[DecisionKey, int]
    worst: Execution | None
    worst_value: Any
    evaluations: int = 0
    infeasible: int = 0
    seconds: float = 0.0
    notes: list[str] = field(default_factory=list)

    @property
    def found(self) -> bool:
        return self.execution is not None

    def outcome(self) -> str:
        """One line: refuted, nothing found, or every run infeasible."""
        if self.execution is not None:
            return f"counterexample after {self.evaluations} runs"
        if self.worst is None:
            return (f"every one of {self.evaluations} adversarial runs was infeasible"
                    + (f" ({self.notes[0]})" if self.notes else ""))
        v = self.worst_value
        shown = f"{float(v):.6g}" if isinstance(v, Fraction) else str(v)
        return (f"no counterexample in {self.evaluations} runs ({self.infeasible} infeasible); "
                f"closest margin {shown}")


def falsify(cps: CPS, margin: Callable[[Execution], Any], seeds: Sequence[Seed], *,
            budget: int = 60, seconds: float = 20.0, horizon: Fraction | None = None,
            until: Fraction | None = None, check: bool = True, target: Any = 0
            ) -> FalsifyResult:
    """Search for a run of ``cps`` with ``margin(execution) < target`` (default ``0``) that passes
    ``CPS.check``; ``target=None`` never stops early (pure minimisation: ``worst`` is the result).

    ``seeds`` are tried first, in order (the proof's worst cases); then coordinate search
    (:func:`search_extreme`, minimising ``margin``) from the seed whose run came closest, with
    the rest of ``budget`` simulations, stopping after ``seconds``. ``check=False`` skips
    ``CPS.check`` (only for callers that check themselves). Never raises
    :class:`InfeasibleRun`."""
    if budget < 1:
        raise InputError(f"budget must be >= 1, got {budget}", field="budget",
                         allowed="integer >= 1 (simulations)")
    t0 = time.perf_counter()
    res = FalsifyResult(None, None, {}, None, None)
    ranked: list[tuple[Any, int, Seed]] = []

    def note(exc: InfeasibleRun) -> None:
        res.infeasible += 1
        msg = str(exc)
        if msg not in res.notes and len(res.notes) < 5:
            res.notes.append(msg)

    def consider(ex: Execution, value: Any, seed: Seed, overrides: dict[DecisionKey, int]
                 ) -> bool:
        ok = not check or cps.check(ex, until=until).ok
        if not ok:
            return False
        if res.worst is None or value < res.worst_value:
            res.worst, res.worst_value = ex, value
        if target is not None and value < target:
            res.execution, res.seed, res.overrides = ex, seed, overrides
            return True
        return False

    for i, sd in enumerate(seeds):
        if res.evaluations >= budget or time.perf_counter() - t0 > seconds:
            break
        res.evaluations += 1
        plant = sd.plant()
        try:
            ex = Simulator(cps, plant, until=until, horizon=horizon).run()
        except InfeasibleRun as exc:
            note(exc)
            continue
        v = margin(ex)
        if consider(ex, v, sd, dict(plant.decisions)):
            break
        ranked.append((v, i, sd))
    if res.execution is None and seeds:
        ranked.sort(key=lambda r: (r[0], r[1]))
        # no feasible seed: the search's random restarts may still find room
        tops = ranked[:2] or [(None, 0, seeds[0])]
        for j, (_, _, sd) in enumerate(tops):
            left = budget - res.evaluations
            if left < 1 or time.perf_counter() - t0 > seconds:
                break
            share = left if j == len(tops) - 1 or left < 2 else left // 2
            try:
                sr = search_extreme(cps, margin, share,
                                    sd.seed, objective=sd.objective, maximize=False,
                                    until=until, horizon=horizon, check=False,
                                    resolution=sd.resolution,
                                    jump_resolution=sd.jump_resolution)
            except InfeasibleRun as exc:
                note(exc)
                res.evaluations += share
                res.infeasible += share - 1
                continue
            res.evaluations += sr.evaluations
            res.infeasible += sr.infeasible
            found = Seed(f"{sd.name}, then coordinate search", sd.objective, sd.resolution,
                         sd.jump_resolution, sr.plant_seed)
            if consider(sr.execution, sr.value, found, dict(sr.overrides)):
                break
    res.seconds = time.perf_counter() - t0
    return res
