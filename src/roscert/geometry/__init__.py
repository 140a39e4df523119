"""2-D geometry generic over the number type (``Fraction``, ``Real``, arb balls).

``Cart2D`` and ``Polar2D`` are ROSCoq's ``Cart2D A`` and ``Polar2D A`` (``src/Vector.v``):
component-wise ring operations on ``Cart2D``; ``Polar2D.rad`` in metres (or m/s for velocities),
``Polar2D.theta`` in radians (or rad/s).  ``norm``, ``polar_theta`` (``polarTheta``),
``polar_theta_sign`` (``polarθSign``), ``cart2polar``/``polar2cart`` and
``rotate_origin_towards`` (``rotateOriginTowardsF``) take an optional
:class:`roscert.reals.Field`; by default it is inferred from the components.
"""

from roscert.geometry._polar import (
    cart2polar,
    norm,
    polar2cart,
    polar_theta,
    polar_theta_sign,
    rotate_origin_towards,
)
from roscert.geometry._vectors import Cart2D, Polar2D

__all__ = [
    "Cart2D",
    "Polar2D",
    "cart2polar",
    "norm",
    "polar2cart",
    "polar_theta",
    "polar_theta_sign",
    "rotate_origin_towards",
]
