"""A stop's zero Twist is never followed by the old command: the keep-alive tick that read the
command in force just before the stop publishes it before the zero, not after (a fault test saw
a non-zero Twist after the stop on a loaded machine)."""

from __future__ import annotations

import threading
import time
from typing import Any

from roscert.geometry import Polar2D
from roscert.loe import Topic
from roscert.ros import DriverAdapter, MemoryTransport, ReceiveInfo, bind, vector3_polar2d


class _StopDuringKeepAlive(MemoryTransport):
    """While the driver's thread publishes a non-zero keep-alive Twist, another thread latches a
    stop; the Twist is logged when its publish returns (as a middleware would put it on the
    wire), so a stop that slips in between shows as zero-then-non-zero."""

    def __init__(self) -> None:
        super().__init__("/race")
        self.driver: DriverAdapter | None = None
        self.wire: list[tuple[float, float]] = []
        self._armed = True

    def publish(self, binding: Any, data: dict[str, Any]) -> int:
        x, z = float(data["linear"]["x"]), float(data["angular"]["z"])
        if (self._armed and self.driver is not None and x != 0.0
                and threading.current_thread().name.startswith("roscert-driver")):
            self._armed = False
            t = threading.Thread(target=self.driver.stop, args=("test stop",))
            t.start()
            t.join(0.3)  # a stop that does not wait for this publish completes meanwhile
        self.wire.append((x, z))
        return super().publish(binding, data)


def test_no_old_command_after_the_stop_zero() -> None:
    tr = _StopDuringKeepAlive()
    vel = bind(Topic("VELOCITY", Polar2D), "/vel", vector3_polar2d())
    drv = DriverAdapter(tr, vel, rate_hz=50, timeout=None)
    tr.driver = drv
    tr.deliver("/vel", {"x": 0.1, "y": 0.0, "z": 0.0}, ReceiveInfo("/peer", 0, tr.now_ns()))
    deadline = time.monotonic() + 10
    while drv.stopped_reason is None and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.1)
    drv.close()
    assert drv.stopped_reason == "test stop"
    first_zero = next(i for i, (x, z) in enumerate(tr.wire) if i > 0 and x == 0.0 and z == 0.0)
    assert all(x == 0.0 and z == 0.0 for x, z in tr.wire[first_zero:]), tr.wire
