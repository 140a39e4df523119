"""A cyber-physical system: locations → agents, topics, the network model and the physical
model, validated at build time; ``CPS.check(execution)`` runs every checker (spec §1.8);
``validate`` and friends check a user's CPS before any verification (``_validate.py``)."""

from roscert.cps._emission import SendWindow, SensorEmission, ZoneAlert
from roscert.cps._parts import (
    Agent,
    DeviceAgent,
    ExternalAgent,
    ExternalSend,
    NetworkModel,
    PhysicalModel,
)
from roscert.cps._periodic import PeriodicSensor, controller_timer
from roscert.cps._system import CPS, CheckReport, CPSBuilder, Execution
from roscert.cps._validate import (
    Conflict,
    check_device_commands,
    check_output_timing,
    jump_conflicts,
    validate,
)
from roscert.loe import DelayBounds  # the network model's delay bounds are loe's accDelDelay

__all__ = [
    "CPS",
    "Agent",
    "CPSBuilder",
    "CheckReport",
    "Conflict",
    "DelayBounds",
    "DeviceAgent",
    "Execution",
    "ExternalAgent",
    "ExternalSend",
    "NetworkModel",
    "PeriodicSensor",
    "PhysicalModel",
    "SendWindow",
    "SensorEmission",
    "ZoneAlert",
    "check_device_commands",
    "check_output_timing",
    "controller_timer",
    "jump_conflicts",
    "validate",
]
