"""Adversarial search: push a chosen quantity of a CPS's runs to its extreme over the corners the
adversarial plant can take (design §3a: the tested half of a certificate's tightness ratio).

An :class:`~roscert.sim.AdversarialPlant` makes only extreme choices and records the sign of
every one (``plant.decisions``: decision key → ±1); ``Objective.overrides`` forces signs. The
search is a local search over these sign vectors: random restarts (fresh seeds for the
unnamed choices) followed by coordinate ascent — flip one recorded decision, keep every other
decision of the incumbent fixed, accept the flip if the objective improves, until no single flip
helps or the budget of simulations is spent. Choices that appear only after a flip (a different
branch of the run) take the objective's preferred sign or a seeded random one.
Results are **tested**, never proved: the search finds a bad run, it does not bound all runs.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from roscert.cps import CPS, CheckReport, Execution
from roscert.errors import InputError
from roscert.sim._engine import InfeasibleRun, Simulator
from roscert.sim._plants import AdversarialPlant, DecisionKey, Objective


@dataclass
class SearchResult:
    """The best run found: its ``execution`` and ``value``; ``overrides`` and ``plant_seed``
    replay it (``AdversarialPlant(Objective(…, overrides=overrides), seed=plant_seed)``);
    ``baseline`` is the value of the plain adversarial plant (the first evaluation, with
    ``seed``); ``evaluations`` simulations were run (``infeasible`` of them raised
    :class:`InfeasibleRun`); ``history`` the best value after each improvement; ``report`` the
    ``CPS.check`` of the best run (``None`` with ``check=False``)."""

    execution: Execution
    value: Any
    overrides: dict[DecisionKey, int]
    plant_seed: int
    baseline: Any
    evaluations: int
    infeasible: int = 0
    restarts: int = 0
    history: list[Any] = field(default_factory=list)
    report: CheckReport | None = None


def search_extreme(cps: CPS, objective_fn: Callable[[Execution], Any], budget: int = 200,
                   seed: int = 0, *, objective: Objective | None = None, maximize: bool = True,
                   until: Fraction | None = None, horizon: Fraction | None = None,
                   check: bool = True, **plant_options: Any) -> SearchResult:
    """Search for the run of ``cps`` maximising (``maximize=False``: minimising)
    ``objective_fn(execution)`` (any totally ordered values: ``Fraction``, ``int``, ``float``)
    within ``budget`` simulations (≥ 1), reproducibly from ``seed``.

    ``objective`` gives the plant's preferred directions (the starting corner; default: none,
    so every choice starts as a seeded random corner); ``plant_options`` go to
    :class:`AdversarialPlant` (``resolution``, ``jump_resolution``). Runs whose choices are
    infeasible are skipped. With ``check`` the best run is checked with ``CPS.check``.
    """
    if budget < 1:
        raise InputError(f"budget must be >= 1, got {budget}", field="budget",
                         allowed="integer >= 1 (simulations)")
    base = objective or Objective()
    rng = random.Random(seed)
    sign = 1 if maximize else -1
    evals = 0
    infeasible = 0

    def run(overrides: dict[DecisionKey, int], pseed: int
            ) -> tuple[Any, Execution, dict[DecisionKey, int]] | None:
        nonlocal evals, infeasible
        evals += 1
        plant = AdversarialPlant(Objective(base.signals, base.timing, overrides), seed=pseed,
                                 **plant_options)
        try:
            ex = Simulator(cps, plant, until=until, horizon=horizon).run()
        except InfeasibleRun:
            infeasible += 1
            return None
        return objective_fn(ex), ex, dict(plant.decisions)

    best: tuple[Any, Execution, dict[DecisionKey, int], int] | None = None
    baseline: Any = None
    history: list[Any] = []
    restarts = 0
    pseed = seed
    while evals < budget:
        start = run(dict(base.overrides), pseed)
        restarts += 1
        if start is not None:
            if baseline is None and restarts == 1:
                baseline = start[0]
            inc_val, inc_ex, inc_dec = start
            if best is None or sign * inc_val > sign * best[0]:
                best = (inc_val, inc_ex, inc_dec, pseed)
                history.append(inc_val)
            improved = True
            while improved and evals < budget:
                improved = False
                keys = list(inc_dec)
                rng.shuffle(keys)
                for k in keys:
                    if evals >= budget:
                        break
                    if k in base.overrides:
                        continue  # the caller fixed it
                    cand = dict(inc_dec)
                    cand[k] = -cand[k]
                    res = run(cand, pseed)
                    if res is None or not sign * res[0] > sign * inc_val:
                        continue
                    inc_val, inc_ex, inc_dec = res
                    improved = True
                    if sign * inc_val > sign * best[0]:
                        best = (inc_val, inc_ex, inc_dec, pseed)
                        history.append(inc_val)
                    break   # re-sweep from the new incumbent
        pseed = rng.randrange(2**32)
    if best is None:
        raise InfeasibleRun(f"every one of {evals} adversarial runs was infeasible",
                            field="cps", allowed="a CPS whose timing bounds admit a run")
    value, ex, dec, ps = best
    report = cps.check(ex, until=until) if check else None
    return SearchResult(ex, value, dec, ps, baseline, evals, infeasible, restarts, history,
                        report)
