"""2-D geometry generic over the number type (``Fraction``, ``Real``, balls, floats).

``Cart2D`` and ``Polar2D`` are ROSCoq's ``Cart2D A`` and ``Polar2D A`` (``src/Vector.v``):
component-wise ring operations on ``Cart2D``; ``Polar2D.rad`` in metres (or m/s for velocities),
``Polar2D.theta`` in radians (or rad/s).
"""

from roscert.geometry._vectors import Cart2D, Polar2D

__all__ = ["Cart2D", "Polar2D"]
