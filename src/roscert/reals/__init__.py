"""Computable reals for certified robot programs (CoRN's ``CR`` in ROSCoq), backed by arb.

* :class:`Real` — a lazily evaluated real; :func:`approx` gives a rational within any ε > 0
  (guaranteed, adaptive precision); :meth:`Real.ball` an arb enclosure for the verifier.
* Functions: :func:`sqrt`, :func:`exp`, :func:`log`, :func:`sin`, :func:`cos`, :func:`tan`,
  :func:`atan`, :func:`atan2` (ROSCoq ``polarTheta``: ``(0, 0) ↦ π/2``), :func:`asin`,
  :func:`acos`, :func:`sinh`, :func:`cosh`, :func:`tanh`, :func:`asinh`, :func:`atanh`,
  :func:`rmin`, :func:`rmax`; constants :data:`pi`, :data:`e`.  Angles are in radians.
* ε-decisions and the program's rounding (spec §2.4): :func:`lt_eps`, :func:`qsign`,
  :func:`q2z_approx`, :func:`r2z_approx`, :func:`tapprox` (``simpleApproximate``),
  :func:`simple_approximate_err`.
* Generic number types: :class:`Field`, :data:`REALS`, :class:`BallField`,
  :class:`~roscert.errors.BranchUndecided`.
* :func:`parse_expr` — a safe expression parser.
"""

from roscert.errors import BranchUndecided, UndecidableError
from roscert.reals._approx import (
    approx,
    lt_eps,
    q2z_approx,
    r2z_approx,
    simple_approximate_err,
    tapprox,
)
from roscert.reals._field import REALS, BallField, Field, RealField, is_negative, qsign
from roscert.reals._parse import parse_expr
from roscert.reals._real import (
    PRECISION_CAP_EXTRA_BITS,
    Arb,
    Real,
    acos,
    asin,
    asinh,
    atan,
    atan2,
    atanh,
    cos,
    cosh,
    e,
    exp,
    log,
    pi,
    rabs,
    rmax,
    rmin,
    sin,
    sinh,
    sqrt,
    tan,
    tanh,
)

__all__ = [
    "PRECISION_CAP_EXTRA_BITS",
    "Arb",
    "REALS",
    "BallField",
    "BranchUndecided",
    "Field",
    "Real",
    "RealField",
    "UndecidableError",
    "acos",
    "approx",
    "asin",
    "asinh",
    "atan",
    "atan2",
    "atanh",
    "cos",
    "cosh",
    "e",
    "exp",
    "is_negative",
    "log",
    "lt_eps",
    "parse_expr",
    "pi",
    "q2z_approx",
    "qsign",
    "r2z_approx",
    "rabs",
    "rmax",
    "rmin",
    "simple_approximate_err",
    "sin",
    "sinh",
    "sqrt",
    "tan",
    "tanh",
    "tapprox",
]
