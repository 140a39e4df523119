"""The real ``roscore`` fixture of ``tests/ros`` (same code, loaded from its file), for the
tutorial's ROS 1 section."""

from __future__ import annotations

import importlib.util
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "roscert_tests_ros_conftest", Path(__file__).resolve().parents[1] / "ros" / "conftest.py")
assert _spec is not None and _spec.loader is not None
_ros = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_ros)

roscore = _ros.roscore
