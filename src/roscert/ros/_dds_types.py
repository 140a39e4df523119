"""ROS 2 message types as Cyclone DDS IDL structs, named the way ``rmw_cyclonedds`` names them.

A ROS 2 message ``<pkg>/msg/<Type>`` travels on the DDS wire as the IDL struct
``<pkg>::msg::dds_::<Type>_`` (the ``dds_`` module and the trailing underscore are rosidl's DDS
mangling), serialised as plain little-endian CDR (XCDR1, encapsulation header ``00 01 00 00``).
The field names, field order and field types below follow the ROS 2 ``.msg`` definitions
(``builtin_interfaces``, ``std_msgs``, ``geometry_msgs``, ``nav_msgs``), so a ROS 2 node on
``rmw_cyclonedds_cpp`` matches these types by name and structure.

``IDL_TYPES`` maps the ROS type name (``"geometry_msgs/Twist"``, the ``pkg/Type`` spelling the
ROS 1 back end and the topic tables use) to the struct class; :func:`idl_type` looks one up with a
clear error.

Units are ROS's (REP 103): metres, radians, metres per second, radians per second; ``Time`` is
seconds and nanoseconds.
"""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Annotated, Any, cast, get_type_hints

from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as idl

from roscert.errors import InputError

# float64[36]: a fixed-size IDL array (a 6×6 row-major covariance in ROS).
Covariance = Annotated[Sequence[idl.float64], idl.array(idl.float64, 36)]


def _zero_covariance() -> list[float]:
    return [0.0] * 36


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    """``builtin_interfaces/msg/Time``: ``sec`` (int32 seconds) and ``nanosec`` (uint32,
    0 ≤ nanosec < 10⁹)."""

    sec: idl.int32 = 0
    nanosec: idl.uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    """``std_msgs/msg/Header`` (ROS 2: no ``seq``): ``stamp`` and ``frame_id``."""

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    """``std_msgs/msg/String`` (the paper's ``ROSCoq/TARGETPOS`` text topic)."""

    data: str = ""


@dataclass
class Int64(IdlStruct, typename="std_msgs::msg::dds_::Int64_"):
    """``std_msgs/msg/Int64``."""

    data: idl.int64 = 0


@dataclass
class Float64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    """``std_msgs/msg/Float64``."""

    data: idl.float64 = 0.0


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    """``geometry_msgs/msg/Vector3``: three float64 components."""

    x: idl.float64 = 0.0
    y: idl.float64 = 0.0
    z: idl.float64 = 0.0


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    """``geometry_msgs/msg/Point``: a position in metres."""

    x: idl.float64 = 0.0
    y: idl.float64 = 0.0
    z: idl.float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    """``geometry_msgs/msg/Quaternion`` (x, y, z, w); the ROS default is the identity ``w = 1``."""

    x: idl.float64 = 0.0
    y: idl.float64 = 0.0
    z: idl.float64 = 0.0
    w: idl.float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    """``geometry_msgs/msg/Pose``: ``position`` and ``orientation``."""

    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    """``geometry_msgs/msg/PoseStamped``: ``header`` and ``pose``."""

    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    """``geometry_msgs/msg/Twist``: ``linear`` (m/s) and ``angular`` (rad/s) velocity."""

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    """``geometry_msgs/msg/PoseWithCovariance``: ``pose`` and ``covariance`` (float64[36])."""

    pose: Pose = field(default_factory=Pose)
    covariance: Covariance = field(default_factory=_zero_covariance)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    """``geometry_msgs/msg/TwistWithCovariance``: ``twist`` and ``covariance`` (float64[36])."""

    twist: Twist = field(default_factory=Twist)
    covariance: Covariance = field(default_factory=_zero_covariance)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    """``nav_msgs/msg/Odometry``: ``header``, ``child_frame_id``, ``pose``, ``twist``."""

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


IDL_TYPES: dict[str, type[IdlStruct]] = {
    "builtin_interfaces/Time": Time,
    "std_msgs/Header": Header,
    "std_msgs/String": String,
    "std_msgs/Int64": Int64,
    "std_msgs/Float64": Float64,
    "geometry_msgs/Vector3": Vector3,
    "geometry_msgs/Point": Point,
    "geometry_msgs/Quaternion": Quaternion,
    "geometry_msgs/Pose": Pose,
    "geometry_msgs/PoseStamped": PoseStamped,
    "geometry_msgs/Twist": Twist,
    "geometry_msgs/PoseWithCovariance": PoseWithCovariance,
    "geometry_msgs/TwistWithCovariance": TwistWithCovariance,
    "nav_msgs/Odometry": Odometry,
}
"""ROS type name (``pkg/Type``) → IDL struct class."""


def ros_type_name(type_name: str) -> str:
    """Normalise a ROS type name to ``pkg/Type``: accepts ``pkg/Type``, ``pkg/msg/Type`` (ROS 2
    spelling) and ``pkg::msg::dds_::Type_`` (the DDS type name)."""
    if "::" in type_name:
        parts = type_name.split("::")
        if len(parts) == 4 and parts[1] == "msg" and parts[2] == "dds_" and parts[3].endswith("_"):
            return f"{parts[0]}/{parts[3][:-1]}"
        return type_name
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return f"{parts[0]}/{parts[2]}"
    return type_name


def dds_type_name(type_name: str) -> str:
    """The DDS type name of a ROS message type: ``geometry_msgs/Twist`` →
    ``geometry_msgs::msg::dds_::Twist_``."""
    return str(idl_type(type_name).__idl_typename__)


def idl_type(type_name: str) -> type[IdlStruct]:
    """The IDL struct class for a ROS type name (any spelling :func:`ros_type_name` accepts)."""
    key = ros_type_name(type_name)
    try:
        return IDL_TYPES[key]
    except KeyError:
        raise InputError(f"no ROS 2 wire type for {type_name!r}", field="type_name",
                         allowed=", ".join(sorted(IDL_TYPES))) from None


# ---------------------------------------------------------------------------------------------
# The shared mapping layer: IDL objects ↔ RosData (transport-neutral nested dicts, see
# roscert.ros._runner.RosData), keyed by ROS type name. Conversions to and from roscert payloads
# are the topic table's (TopicBinding.to_ros / from_ros); this only changes the container.

_INT_RANGES = {"int8": (-(2**7), 2**7 - 1), "uint8": (0, 2**8 - 1),
               "int16": (-(2**15), 2**15 - 1), "uint16": (0, 2**16 - 1),
               "int32": (-(2**31), 2**31 - 1), "uint32": (0, 2**32 - 1),
               "int64": (-(2**63), 2**63 - 1), "uint64": (0, 2**64 - 1)}

# field kind: ("float",) | ("int", lo, hi) | ("str",) | ("struct", cls) | ("array", length)
_Kind = tuple[Any, ...]
_SCHEMAS: dict[type, dict[str, _Kind]] = {}


def _schema(cls: type[IdlStruct]) -> dict[str, _Kind]:
    """Field kinds of an IDL struct, from its annotations (computed once per class)."""
    cached = _SCHEMAS.get(cls)
    if cached is not None:
        return cached
    hints = get_type_hints(cls, include_extras=True)
    out: dict[str, _Kind] = {}
    for f in fields(cast(Any, cls)):
        hint = hints[f.name]
        meta = getattr(hint, "__metadata__", ())
        if isinstance(hint, type) and issubclass(hint, IdlStruct):
            out[f.name] = ("struct", hint)
        elif hint is str:
            out[f.name] = ("str",)
        elif meta and isinstance(meta[0], idl.array):
            out[f.name] = ("array", meta[0].length)
        elif meta and meta[0] in ("float64", "float32"):
            out[f.name] = ("float",)
        elif meta and meta[0] in _INT_RANGES:
            lo, hi = _INT_RANGES[meta[0]]
            out[f.name] = ("int", lo, hi)
        else:  # a programming error in this module, not user input
            raise TypeError(f"unsupported IDL field {cls.__name__}.{f.name}: {hint!r}")
    _SCHEMAS[cls] = out
    return out


def _bad(path: str, value: Any, allowed: str) -> InputError:
    return InputError(f"{path}: {value!r} is not {allowed}", field=path, allowed=allowed)


def _to_float(path: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _bad(path, value, "a float64 (int or float)")
    return float(value)


def _build(cls: type[IdlStruct], data: Mapping[str, Any], path: str) -> IdlStruct:
    schema = _schema(cls)
    if not isinstance(data, Mapping):
        raise _bad(path, data, f"a mapping with fields of {cls.__idl_typename__}")
    unknown = set(data) - set(schema)
    if unknown:
        name = sorted(unknown)[0]
        raise InputError(f"{path}.{name}: no such field in {cls.__idl_typename__}",
                         field=f"{path}.{name}", allowed=", ".join(schema))
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        kind, fpath = schema[name], f"{path}.{name}"
        if kind[0] == "struct":
            kwargs[name] = _build(kind[1], value, fpath)
        elif kind[0] == "float":
            kwargs[name] = _to_float(fpath, value)
        elif kind[0] == "int":
            if isinstance(value, bool) or not isinstance(value, int) \
                    or not kind[1] <= value <= kind[2]:
                raise _bad(fpath, value, f"an integer in {kind[1]}..{kind[2]}")
            kwargs[name] = value
        elif kind[0] == "str":
            if not isinstance(value, str):
                raise _bad(fpath, value, "a string")
            kwargs[name] = value
        else:
            if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence) \
                    or len(value) != kind[1]:
                raise _bad(fpath, value, f"a sequence of exactly {kind[1]} float64")
            kwargs[name] = [_to_float(f"{fpath}[{i}]", v) for i, v in enumerate(value)]
    return cls(**kwargs)


def to_idl(type_name: str, data: Mapping[str, Any]) -> IdlStruct:
    """Build the IDL object of ROS type ``type_name`` from :data:`~roscert.ros._runner.RosData`
    (nested dicts with the ROS field names). Missing fields take the ROS defaults (0, "",
    identity quaternion, zero covariance); an unknown field, a wrong type or an out-of-range
    integer raises ``InputError`` naming the field path (e.g. ``Twist.linear.x``)."""
    cls = idl_type(type_name)
    return _build(cls, data, ros_type_name(type_name).split("/")[-1])


def from_idl(obj: IdlStruct) -> dict[str, Any]:
    """The :data:`~roscert.ros._runner.RosData` of an IDL object: every field, nested structs as
    dicts, arrays as lists, in the ROS field order."""
    out: dict[str, Any] = {}
    for name, kind in _schema(type(obj)).items():
        value = getattr(obj, name)
        if kind[0] == "struct":
            out[name] = from_idl(value)
        elif kind[0] == "array":
            out[name] = list(value)
        else:
            out[name] = value
    return out
