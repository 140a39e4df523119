"""The discrete-event simulator (the embedded default back end): plants, executions, campaigns,
adversarial search and counterexample shrinking.

* :func:`simulate` / :class:`Simulator` — one execution of a CPS (sensors included, through their
  :class:`~roscert.cps.SensorEmission`); :func:`simulate_many` — one per seed, chunkable;
* plants — :class:`NominalPlant`, :class:`RandomPlant`, :class:`AdversarialPlant`
  (:class:`Objective`), :class:`SchedulePlant` (replay/record time choices);
* :func:`search_extreme` — push a quantity to its extreme over the adversary's decisions;
* :func:`falsify` — search for a checked counterexample from the proof's worst cases
  (:class:`Seed`), never raising on infeasible runs (:class:`FalsifyResult`);
* :func:`shrink` — minimise a failing :class:`Schedule` or choice sequence;
* :func:`unicycle_campaign` — vectorised float campaigns of the unicycle.
"""

from roscert.sim._campaign import CampaignResult, unicycle_campaign
from roscert.sim._engine import InfeasibleRun, Simulator, simulate, simulate_many
from roscert.sim._falsify import FalsifyResult, Seed, corner_seeds, falsify, resolution_for
from roscert.sim._plants import (
    PLANTS,
    AdversarialPlant,
    Choice,
    NominalPlant,
    Objective,
    Plant,
    RandomPlant,
    SchedulePlant,
    make_plant,
)
from roscert.sim._search import SearchResult, search_extreme
from roscert.sim._shrink import Schedule, ShrinkResult, shrink, simplest_between

__all__ = [
    "PLANTS",
    "AdversarialPlant",
    "CampaignResult",
    "FalsifyResult",
    "Choice",
    "InfeasibleRun",
    "NominalPlant",
    "Objective",
    "Plant",
    "RandomPlant",
    "Schedule",
    "SchedulePlant",
    "Seed",
    "SearchResult",
    "ShrinkResult",
    "Simulator",
    "corner_seeds",
    "falsify",
    "make_plant",
    "resolution_for",
    "search_extreme",
    "shrink",
    "simplest_between",
    "simulate",
    "simulate_many",
    "unicycle_campaign",
]
