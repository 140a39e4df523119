"""One error root for roscert.

Every public error is a :class:`RoscertError`. Errors about user input carry the bad ``field``
and the ``allowed`` range so that the CLI can print one line naming both.
"""

from __future__ import annotations


class RoscertError(Exception):
    """Root of every error roscert raises on purpose.

    ``field`` names the offending input (a parameter, an argument, a topic, …) and ``allowed``
    describes what would have been accepted; both are optional for errors that are not about a
    single input.
    """

    def __init__(self, message: str, *, field: str | None = None, allowed: str | None = None):
        self.field = field
        self.allowed = allowed
        parts = [message]
        if field is not None and field not in message:
            parts.insert(0, f"{field}:")
        if allowed is not None and allowed not in message:
            parts.append(f"(allowed: {allowed})")
        super().__init__(" ".join(parts))


class InputError(RoscertError):
    """A value given by a user (CLI argument, file, parameter) is malformed or out of range."""


class ParseError(InputError):
    """An expression or file could not be parsed; ``position`` is the 0-based offset of the bad token."""

    def __init__(self, message: str, *, position: int | None = None, field: str | None = None,
                 allowed: str | None = None):
        self.position = position
        super().__init__(message, field=field, allowed=allowed)


class DomainError(RoscertError):
    """A real-number operation was applied outside its domain (sqrt of a negative, log of 0, …)."""


class PrecisionError(RoscertError):
    """A computable real could not be evaluated within the precision cap (e.g. a divisor that
    cannot be separated from zero)."""


class AssumptionError(InputError):
    """A parameter set breaks an assumption a certificate relies on (e.g. ``delayLargeEnough``)."""


class SpecError(RoscertError):
    """A CPS is ill-formed: an undeclared topic, an agent without a location, an empty envelope, …"""


class VerificationError(RoscertError):
    """The verifier could not establish a claim (budget exhausted, solver unknown, …)."""


class UndecidableError(RoscertError, TypeError):
    """An exact decision was asked of computable reals where only an ε-approximate one exists
    (``<``, ``==``, ``bool`` on a :class:`roscert.reals.Real`; use ``lt_eps`` or ``approx``).

    It is also a :class:`TypeError`, as Python raises for unorderable types."""


class BranchUndecided(RoscertError):
    """An interval (arb ball) decision could not be settled: the ball straddles the branch point
    (a sign test on a ball containing 0, a polar angle on a ball touching the negative x-axis, …).
    Region branch-and-bound catches it and splits the box."""
