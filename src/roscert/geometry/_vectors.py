from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Generic, TypeVar

T = TypeVar("T")


@dataclass(frozen=True, slots=True)
class Cart2D(Generic[T]):
    """A Cartesian pair ``(x, y)`` (ROSCoq ``Cart2D``; fields ``X``, ``Y``), e.g. metres."""

    x: T
    y: T

    def __add__(self, other: Cart2D[Any]) -> Cart2D[Any]:
        return Cart2D(self.x + other.x, self.y + other.y)

    def __sub__(self, other: Cart2D[Any]) -> Cart2D[Any]:
        return Cart2D(self.x - other.x, self.y - other.y)

    def __neg__(self) -> Cart2D[Any]:
        return Cart2D(-self.x, -self.y)  # type: ignore[operator]

    def scale(self, k: Any) -> Cart2D[Any]:
        """Multiply both components by the scalar ``k``."""
        return Cart2D(k * self.x, k * self.y)

    def norm_sqr(self) -> Any:
        """``X² + Y²`` (ROSCoq ``normSqr``), exact for exact components."""
        return self.x * self.x + self.y * self.y  # type: ignore[operator]


@dataclass(frozen=True, slots=True)
class Polar2D(Generic[T]):
    """A polar pair (ROSCoq ``Polar2D``): ``rad`` (radius, or linear velocity in m/s for a
    velocity command) and ``theta`` (angle in radians, or angular velocity in rad/s)."""

    rad: T
    theta: T
