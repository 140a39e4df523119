"""Agents: the handler protocol, software agents and their semantics, device (hardware) specs."""

from roscert.agents._device import (
    DeviceEnvelope,
    DeviceSpec,
    EnvelopePhase,
    QInterval,
    VelocityEnvelope,
)
from roscert.agents._handler import Handler, PureHandler, SoftwareAgent

__all__ = [
    "DeviceEnvelope",
    "DeviceSpec",
    "EnvelopePhase",
    "Handler",
    "PureHandler",
    "QInterval",
    "SoftwareAgent",
    "VelocityEnvelope",
]
