"""roscert: certified robot programs.

A Python realisation of ROSCoq (Anand & Knepper, ITP 2015): robot controllers written as pure
message handlers over exact computable reals, hardware and network specifications written as
checkable constraints, a verifier that computes certificates, a simulator, and a ROS back end that
runs the very same handler objects.
"""

from roscert.errors import (
    AssumptionError,
    DomainError,
    InputError,
    ParseError,
    PrecisionError,
    RoscertError,
    SpecError,
    VerificationError,
)

__version__ = "0.1.0"

__all__ = [
    "AssumptionError",
    "DomainError",
    "InputError",
    "ParseError",
    "PrecisionError",
    "RoscertError",
    "SpecError",
    "VerificationError",
    "__version__",
]
