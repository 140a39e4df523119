"""Run roscert software agents on ROS: the ROS 1 back end (rospy, real ``roscore``), the ROS 2 wire
(Cyclone DDS), message conversions, delay scheduling, the Twist keep-alive driver adapter, a live
simulated robot, bag recording, recorded runs as traces (:func:`read_run`: a JSON Lines trace
and its odometry, or a bag) and the runtime monitor. See ``docs/ros-mapping.md``.

The DDS names load lazily (on first use) so that importing ``roscert.ros`` for its data types
does not import Cyclone DDS."""

from typing import TYPE_CHECKING

from roscert._lazy import lazy_names
from roscert.ros._bag import (
    BagMessage,
    RecordingTransport,
    bag_format,
    iter_bag,
    read_bag,
    write_bag,
)
from roscert.ros._bag_trace import (
    TRACE_TOPIC,
    OdometryWriter,
    RecordedRun,
    RecoveredOdometry,
    bag_run,
    has_trace_topic,
    odometry_path,
    read_odometry_jsonl,
    read_run,
    recover_odometry_jsonl,
    topics_run,
    trace_bag_messages,
    wall_epoch_ns,
    write_odometry_jsonl,
)
from roscert.ros._convert import (
    Codec,
    OdomSample,
    bind,
    float_to_rational,
    odometry_sample,
    pose_stamped_cart2d,
    rational_to_float,
    twist_polar2d,
    vector3_cart2d,
    vector3_polar2d,
)
from roscert.ros._driver import DriverAdapter, Heartbeat
from roscert.ros._loop import SENDS_KEPT, LiveLoop, LoopNames, RosExample
from roscert.ros._master import RosMaster, free_port, master_ready
from roscert.ros._memory import MemoryTransport
from roscert.ros._monitor import Breach, MonitorBounds, MonitorVerdict, OdomBox, RuntimeMonitor
from roscert.ros._ros1 import Ros1Transport
from roscert.ros._runner import (
    Clock,
    NodeRunner,
    ReceiveInfo,
    RosData,
    Scheduler,
    TopicBinding,
    TraceRecorder,
    Transport,
    tune_for_timing,
)
from roscert.ros._simrobot import SimRobot

if TYPE_CHECKING:
    from roscert.ros._dds import DdsTransport, check_loopback_config, connect, loopback_config

__getattr__ = lazy_names(__name__, "_dds", frozenset(
    {"DdsTransport", "check_loopback_config", "connect", "loopback_config"}))

__all__ = [
    "free_port",
    "master_ready",
    "SENDS_KEPT",
    "TRACE_TOPIC",
    "OdometryWriter",
    "RecordedRun",
    "RecoveredOdometry",
    "bag_run",
    "has_trace_topic",
    "iter_bag",
    "topics_run",
    "odometry_path",
    "read_odometry_jsonl",
    "read_run",
    "recover_odometry_jsonl",
    "trace_bag_messages",
    "wall_epoch_ns",
    "write_odometry_jsonl",
    "BagMessage",
    "Breach",
    "Clock",
    "Codec",
    "DdsTransport",
    "DriverAdapter",
    "Heartbeat",
    "LiveLoop",
    "MemoryTransport",
    "RosMaster",
    "LoopNames",
    "MonitorBounds",
    "MonitorVerdict",
    "NodeRunner",
    "OdomBox",
    "OdomSample",
    "ReceiveInfo",
    "RecordingTransport",
    "Ros1Transport",
    "RosData",
    "RosExample",
    "RuntimeMonitor",
    "Scheduler",
    "SimRobot",
    "TopicBinding",
    "TraceRecorder",
    "Transport",
    "bag_format",
    "bind",
    "check_loopback_config",
    "connect",
    "float_to_rational",
    "loopback_config",
    "odometry_sample",
    "pose_stamped_cart2d",
    "rational_to_float",
    "read_bag",
    "tune_for_timing",
    "twist_polar2d",
    "vector3_cart2d",
    "vector3_polar2d",
    "write_bag",
]
