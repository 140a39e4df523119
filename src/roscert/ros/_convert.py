"""Conversions between roscert payloads (exact rationals) and ROS messages (float64 fields).

Floats become rationals **exactly**: ``Fraction(x)`` is the binary64 value itself, no decimal
detour (ROSCoq's shims pasted decimal strings, §4.7, or floored to µs, §4.6). Optionally the exact
value is then rounded to a documented grid ``1/resolution`` (round half to even), e.g.
``resolution=1000`` keeps millimetres — the caller chooses; ``None`` keeps every bit. NaN and ±∞ are
rejected with an :class:`~roscert.errors.InputError`, never passed on.

Rationals become floats by ``float(Fraction)``, which is correctly rounded (error ≤ ½ ulp).

Each :class:`Codec` is one ROS type's view of one payload type; :func:`bind` makes the topic-table
row (:class:`~roscert.ros._runner.TopicBinding`). The mappings (documented in ``docs/ros-mapping.md``):

* ``geometry_msgs/Vector3`` ↔ ``Cart2D`` (``x``, ``y``; ``z = 0``) — :func:`vector3_cart2d`;
* ``geometry_msgs/Vector3`` ↔ ``Polar2D`` (``x`` = ``rad``, linear m/s; ``y`` = ``theta``, angular
  rad/s; the Java shim's ``icreate_vel`` layout) — :func:`vector3_polar2d`;
* ``geometry_msgs/Twist`` ↔ ``Polar2D`` (``linear.x`` = ``rad``, ``angular.z`` = ``theta``; other
  components must be 0 when read) — :func:`twist_polar2d`;
* ``geometry_msgs/PoseStamped`` → ``Cart2D`` target (``pose.position.x/y``; what RViz's "2D Nav
  Goal" publishes on ``/move_base_simple/goal``; orientation ignored) — :func:`pose_stamped_cart2d`;
* ``nav_msgs/Odometry`` ↔ :class:`OdomSample` (pose x, y, yaw; twist linear.x, angular.z; stamp)
  — :func:`odometry_sample`.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from roscert.errors import InputError
from roscert.geometry import Cart2D, Polar2D
from roscert.loe import Topic
from roscert.ros._runner import NS_PER_S, RosData, TopicBinding


def float_to_rational(x: float, *, resolution: int | None = None, field: str = "value") -> Fraction:
    """The exact rational value of the binary64 ``x``, optionally rounded to the nearest multiple of
    ``1/resolution`` (ties to even). Raises :class:`InputError` on NaN/∞ naming ``field``."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise InputError(f"{field} must be a number, got {x!r}", field=field, allowed="finite float")
    if isinstance(x, float) and not math.isfinite(x):
        raise InputError(f"{field} must be finite, got {x!r}", field=field, allowed="finite float")
    if isinstance(x, int):
        if abs(x) > _FLOAT64_MAX:  # no float64 field holds it
            raise InputError(f"{field} = {x.bit_length()}-bit integer is beyond float64",
                             field=field, allowed="|value| <= 1.8e308")
        x = float(x)  # the binary64 a float64 field carries (2^62 - 1 arrives as 2^62)
    q = Fraction(x)
    if resolution is None:
        return q
    if resolution <= 0:
        raise InputError(f"resolution must be > 0, got {resolution}", field="resolution",
                         allowed="integer > 0 (grid 1/resolution)")
    return Fraction(round(q * resolution), resolution)


def rational_to_float(q: Any, *, field: str = "value") -> float:
    """``float(q)``: correctly rounded for ``Fraction``/``int``; any number type with ``__float__``
    (e.g. a computable real's rational approximation) is accepted. The result must be finite."""
    try:
        x = float(q)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"{field} cannot be sent as float64: {q!r}", field=field,
                         allowed="a finite real number") from exc
    if not math.isfinite(x):
        raise InputError(f"{field} is not finite as float64: {q!r}", field=field,
                         allowed="|value| < 1.8e308")
    return x


def stamp_to_ns(stamp: Mapping[str, Any]) -> int:
    """Nanoseconds of a neutral header stamp ``{"sec", "nanosec"}``."""
    return int(stamp["sec"]) * NS_PER_S + int(stamp["nanosec"])


def ns_to_stamp(ns: int) -> dict[str, int]:
    sec, nanosec = divmod(ns, NS_PER_S)
    return {"sec": sec, "nanosec": nanosec}


@dataclass(frozen=True)
class Codec:
    """How one payload type is carried by one ROS type: ``to_ros`` (payload → neutral data) and
    ``from_ros`` (neutral data → payload)."""

    ros_type: str
    to_ros: Callable[[Any], dict[str, Any]]
    from_ros: Callable[[RosData], Any]


def bind(topic: Topic, ros_name: str, codec: Codec) -> TopicBinding:
    """The topic-table row carrying ``topic`` on ROS topic ``ros_name`` with ``codec``."""
    return TopicBinding(topic, ros_name, codec.ros_type, codec.to_ros, codec.from_ros)


def _vec(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> dict[str, float]:
    return {"x": x, "y": y, "z": z}


def vector3_cart2d(resolution: int | None = None) -> Codec:
    """``geometry_msgs/Vector3`` ↔ ``Cart2D`` of rationals (metres); ``z`` is written 0 and must be
    0 when read."""

    def to_ros(p: Cart2D[Any]) -> dict[str, Any]:
        return _vec(rational_to_float(p.x, field="x"), rational_to_float(p.y, field="y"))

    def from_ros(d: RosData) -> Cart2D[Fraction]:
        _require_zero(d["z"], "z")
        return Cart2D(float_to_rational(d["x"], resolution=resolution, field="x"),
                      float_to_rational(d["y"], resolution=resolution, field="y"))

    return Codec("geometry_msgs/Vector3", to_ros, from_ros)


def vector3_polar2d(resolution: int | None = None) -> Codec:
    """``geometry_msgs/Vector3`` ↔ ``Polar2D`` velocity command: ``x`` = ``rad`` (m/s), ``y`` =
    ``theta`` (rad/s), ``z`` = 0 — the layout of the Java shim's ``icreate_vel`` topic."""

    def to_ros(p: Polar2D[Any]) -> dict[str, Any]:
        return _vec(rational_to_float(p.rad, field="rad"),
                    rational_to_float(p.theta, field="theta"))

    def from_ros(d: RosData) -> Polar2D[Fraction]:
        _require_zero(d["z"], "z")
        return Polar2D(float_to_rational(d["x"], resolution=resolution, field="x"),
                       float_to_rational(d["y"], resolution=resolution, field="y"))

    return Codec("geometry_msgs/Vector3", to_ros, from_ros)


def twist_polar2d(resolution: int | None = None) -> Codec:
    """``geometry_msgs/Twist`` ↔ ``Polar2D`` of a differential drive: ``linear.x`` = ``rad``
    (m/s), ``angular.z`` = ``theta`` (rad/s); the other four components are written 0 and must be 0
    when read (a differential drive cannot follow them)."""

    def to_ros(p: Polar2D[Any]) -> dict[str, Any]:
        return {"linear": _vec(x=rational_to_float(p.rad, field="rad")),
                "angular": _vec(z=rational_to_float(p.theta, field="theta"))}

    def from_ros(d: RosData) -> Polar2D[Fraction]:
        lin, ang = d["linear"], d["angular"]
        for name, v in (("linear.y", lin["y"]), ("linear.z", lin["z"]),
                        ("angular.x", ang["x"]), ("angular.y", ang["y"])):
            _require_zero(v, name)
        return Polar2D(float_to_rational(lin["x"], resolution=resolution, field="linear.x"),
                       float_to_rational(ang["z"], resolution=resolution, field="angular.z"))

    return Codec("geometry_msgs/Twist", to_ros, from_ros)


GOAL_FRAMES = ("", "map", "odom")
"""Frames accepted for goals: the robot's initial pose is the origin of ``map`` and ``odom`` (no tf is
run), as ``TARGETPOS`` is relative to the initial pose (spec §2.3)."""


def pose_stamped_cart2d(resolution: int | None = None, *,
                        frames: tuple[str, ...] = GOAL_FRAMES) -> Codec:
    """``geometry_msgs/PoseStamped`` (RViz "2D Nav Goal", ``/move_base_simple/goal``) → ``Cart2D``
    target (``pose.position.x``, ``.y``, metres). The goal's orientation is ignored (the iCreate
    program only moves to a point). A frame outside ``frames`` is an :class:`InputError`."""

    def to_ros(p: Cart2D[Any]) -> dict[str, Any]:
        return {"header": {"stamp": ns_to_stamp(0), "frame_id": "map"},
                "pose": {"position": _vec(rational_to_float(p.x, field="x"),
                                          rational_to_float(p.y, field="y")),
                         "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}

    def from_ros(d: RosData) -> Cart2D[Fraction]:
        frame = d["header"]["frame_id"].lstrip("/")
        if frame not in frames:
            raise InputError(f"goal frame {frame!r} is not supported", field="header.frame_id",
                             allowed=", ".join(repr(f) for f in frames))
        pos = d["pose"]["position"]
        return Cart2D(float_to_rational(pos["x"], resolution=resolution, field="position.x"),
                      float_to_rational(pos["y"], resolution=resolution, field="position.y"))

    return Codec("geometry_msgs/PoseStamped", to_ros, from_ros)


@dataclass(frozen=True, slots=True)
class OdomSample:
    """One odometry reading as exact rationals: position ``x``, ``y`` (metres, odom frame = initial
    pose), heading ``theta`` (radians, yaw), linear velocity ``v`` (m/s, body x), angular velocity
    ``omega`` (rad/s) and ``stamp_ns`` (the header stamp, nanoseconds)."""

    x: Fraction
    y: Fraction
    theta: Fraction
    v: Fraction
    omega: Fraction
    stamp_ns: int


_FLOAT64_MAX = int(sys.float_info.max)


def yaw_to_quaternion(theta: float) -> dict[str, float]:
    return {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2), "w": math.cos(theta / 2)}


def quaternion_to_yaw(q: Mapping[str, float]) -> float:
    """Yaw (rotation about z, radians in (−π, π]) of a unit quaternion, in float64 (measured data)."""
    x, y, z, w = (rational_to_float(float_to_rational(q[k], field=f"orientation.{k}"),
                                    field=f"orientation.{k}") for k in "xyzw")
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def odometry_sample(resolution: int | None = None, *, frame_id: str = "odom",
                    child_frame_id: str = "base_link",
                    pose_covariance: Sequence[float] | None = None) -> Codec:
    """``nav_msgs/Odometry`` ↔ :class:`OdomSample`. The pose covariance is written as
    ``pose_covariance`` (36 floats, row-major over x, y, z, roll, pitch, yaw; e.g.
    :func:`box_covariance` of a certificate's box) or zeros (unknown); the twist covariance as
    zeros. Covariances are ignored when read; only the planar components are used."""
    if pose_covariance is not None:
        pose_cov = [rational_to_float(v, field="pose_covariance") for v in pose_covariance]
        if len(pose_cov) != 36:
            raise InputError(f"pose_covariance has {len(pose_cov)} entries", field="pose_covariance",
                             allowed="36 floats (6x6 row-major)")
    else:
        pose_cov = [0.0] * 36

    def to_ros(s: OdomSample) -> dict[str, Any]:
        return {"header": {"stamp": ns_to_stamp(s.stamp_ns), "frame_id": frame_id},
                "child_frame_id": child_frame_id,
                "pose": {"pose": {"position": _vec(rational_to_float(s.x, field="x"),
                                                   rational_to_float(s.y, field="y")),
                                  "orientation": yaw_to_quaternion(
                                      rational_to_float(s.theta, field="theta"))},
                         "covariance": list(pose_cov)},
                "twist": {"twist": {"linear": _vec(x=rational_to_float(s.v, field="v")),
                                    "angular": _vec(z=rational_to_float(s.omega,
                                                                        field="omega"))},
                          "covariance": [0.0] * 36}}

    def from_ros(d: RosData) -> OdomSample:
        pose = d["pose"]["pose"]
        tw = d["twist"]["twist"]
        r = resolution
        return OdomSample(
            float_to_rational(pose["position"]["x"], resolution=r, field="pose.position.x"),
            float_to_rational(pose["position"]["y"], resolution=r, field="pose.position.y"),
            float_to_rational(quaternion_to_yaw(pose["orientation"]), resolution=r,
                              field="pose.orientation"),
            float_to_rational(tw["linear"]["x"], resolution=r, field="twist.linear.x"),
            float_to_rational(tw["angular"]["z"], resolution=r, field="twist.angular.z"),
            stamp_to_ns(d["header"]["stamp"]))

    return Codec("nav_msgs/Odometry", to_ros, from_ros)


def box_covariance(x: tuple[Fraction, Fraction], y: tuple[Fraction, Fraction],
                   theta: tuple[Fraction, Fraction] | None = None) -> list[float]:
    """A diagonal pose covariance (36 floats) from a box: the variance of x, y (m²) and yaw
    (rad²) is the squared half-width of the box's interval, i.e. one standard deviation spans
    the box. A box is a hard bound, not a distribution: this tells ROS 2 consumers (RViz2,
    filters) how far the pose may be from the value, in the one form ``nav_msgs/Odometry``
    has. z, roll and pitch are exact (0) for a planar robot."""
    cov = [0.0] * 36
    for i, iv in ((0, x), (1, y), (5, theta)):
        if iv is not None:
            half = (iv[1] - iv[0]) / 2
            cov[7 * i] = rational_to_float(half * half, field="covariance")
    return cov


def _require_zero(v: float, name: str) -> None:
    if v != 0.0:
        raise InputError(f"{name} must be 0 for this mapping, got {v!r}", field=name, allowed="0")
