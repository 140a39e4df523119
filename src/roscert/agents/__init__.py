"""Agents: the handler protocol, software agents and their semantics, device (hardware) specs."""

from roscert.agents._device import (
    DeviceEnvelope,
    DeviceSpec,
    EnvelopePhase,
    QInterval,
    VelocityEnvelope,
)
from roscert.agents._handler import Handler, PureHandler, SoftwareAgent
from roscert.agents._semantics import check_sw_semantics, check_sw_semantics_legacy
from roscert.loe._utils import proc_out_msgs

__all__ = [
    "DeviceEnvelope",
    "DeviceSpec",
    "EnvelopePhase",
    "Handler",
    "PureHandler",
    "QInterval",
    "SoftwareAgent",
    "VelocityEnvelope",
    "check_sw_semantics",
    "check_sw_semantics_legacy",
    "proc_out_msgs",
]
