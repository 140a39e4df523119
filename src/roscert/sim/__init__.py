"""The discrete-event simulator (the embedded default back end): plants, executions, campaigns."""

from roscert.sim._campaign import CampaignResult, unicycle_campaign
from roscert.sim._engine import InfeasibleRun, Simulator, simulate, simulate_many
from roscert.sim._plants import (
    PLANTS,
    AdversarialPlant,
    NominalPlant,
    Objective,
    Plant,
    RandomPlant,
    make_plant,
)

__all__ = [
    "PLANTS",
    "AdversarialPlant",
    "CampaignResult",
    "InfeasibleRun",
    "NominalPlant",
    "Objective",
    "Plant",
    "RandomPlant",
    "Simulator",
    "make_plant",
    "simulate",
    "simulate_many",
    "unicycle_campaign",
]
