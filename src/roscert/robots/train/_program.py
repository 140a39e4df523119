"""The train's program (spec §3, ``examples/train.v``): its topics and ``SwControllerProgram``.

This file is what a train certificate's ``program_sha256`` names: changing the program (or its
topics) changes the hash and voids the certificate."""

from __future__ import annotations

from fractions import Fraction

from roscert.agents import PureHandler
from roscert.loe import Topic

MOTOR = Topic("MOTOR", Fraction)
"""``MOTOR``: the velocity command, m/s (payload ℚ)."""
PSENSOR = Topic("PSENSOR", bool)
"""``PSENSOR``: an alert; the payload is the side (``left = False``, ``right = True``)."""


def controller_program(speed: Fraction) -> PureHandler:
    """``liftToMesg (SwControllerProgram speed)``: a right alert → ``−speed``, a left alert →
    ``+speed`` (m/s), sent immediately on ``MOTOR``."""
    return PureHandler(PSENSOR, MOTOR, lambda side: [(Fraction(0), -speed if side else speed)])
