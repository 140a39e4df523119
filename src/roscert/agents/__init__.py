"""Agents: the handler protocol, software agents and their semantics, device (hardware) specs."""

from roscert.agents._handler import Handler, PureHandler, SoftwareAgent

__all__ = ["Handler", "PureHandler", "SoftwareAgent"]
