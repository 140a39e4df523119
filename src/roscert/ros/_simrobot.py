"""A simulated differential-drive robot as a live ROS node: ``/cmd_vel`` in, ``/odom`` out.

The plant is the simulator's (:mod:`roscert.sim` plants resolving a :class:`~roscert.physics.
VelocityActuator` ``HwAgent`` spec), driven in real time: when a ``Twist`` with a *new* command
arrives at event time ``tm`` (repeats of the command in force, as a keep-alive driver sends them, are
not new commands), each velocity signal continues from its current value ``f(tm)`` with the signal the
plant picks inside ``changesTo(f, tm, ·, target, reacTime, ε(cmd))``. The pose is the unicycle
integral of those exact piecewise-linear signals (:class:`roscert.physics.UnicyclePath`, heading
exact, position evaluated in floats for publishing). ``nav_msgs/Odometry`` is published at
``rate_hz`` in frame ``odom`` (origin = initial pose), child ``base_link``; no tf.

The robot keeps only the signals since the last new command (local time ``s = t − tm``), starting
from the pose at ``tm`` (heading exact, position as evaluated for publishing): each odometry tick
and each command costs the same after hours as after a second, and memory does not grow (the whole
history made every tick O(number of commands so far): 50 ms after 600 commands, 340 ms after
2,400, holding the GIL).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Sequence
from fractions import Fraction
from typing import Any

from roscert.errors import InputError
from roscert.geometry import Polar2D
from roscert.loe import Topic
from roscert.physics import PiecewisePolynomial, UnicyclePath, VelocityActuator
from roscert.ros._convert import OdomSample, bind, float_to_rational, odometry_sample, twist_polar2d
from roscert.ros._runner import NS_PER_S, Clock, ReceiveInfo, RosData, Scheduler, Transport
from roscert.sim import Plant

ODOM = Topic("ODOM", OdomSample)
TWIST_IN = Topic("CMD_VEL", Polar2D)

COMMANDS_KEPT = 1024
"""How many of the latest new commands :attr:`SimRobot.commands` keeps."""


def _from(signal: PiecewisePolynomial, t: Fraction) -> PiecewisePolynomial:
    """``signal`` (absolute time) from ``t`` on, as a signal of the local time ``s = t' − t``."""
    r = signal.refined([t])
    i = r.knots.index(t)
    return PiecewisePolynomial([k - t for k in r.knots[i:]], r.coeffs[i:]).simplified()


class SimRobot:
    """Live unicycle plant obeying ``actuator`` (``reacTime``, ``motorPrec``), choices by ``plant``.

    ``clock`` is the run's event clock (time 0 = the robot at rest at the origin). ``cmd_vel`` and
    ``odom`` are the ROS names; ``rate_hz`` the odometry rate (exact rational, Hz);
    ``pose_covariance`` the covariance each ``/odom`` carries (see :func:`~roscert.ros.odometry_sample`).
    :attr:`commands` holds the last :data:`COMMANDS_KEPT` new commands ``(tm, cmd)``,
    :attr:`command_count` counts them all.
    """

    def __init__(self, transport: Transport, actuator: VelocityActuator, plant: Plant, *,
                 clock: Clock, cmd_vel: str = "/cmd_vel", odom: str = "/odom",
                 rate_hz: Fraction | int = 20,
                 pose_covariance: Sequence[float] | None = None) -> None:
        if len(actuator.signals) != 2:
            raise InputError("the simulated robot needs a (linear, angular) actuator",
                             field="actuator.signals", allowed="two signals: linear, angular")
        if rate_hz <= 0:
            raise InputError(f"rate_hz must be > 0, got {rate_hz}", field="rate_hz",
                             allowed="rational > 0 (Hz)")
        self.transport = transport
        self.actuator = actuator
        self.plant = plant
        self.clock = clock
        self._lock = threading.Lock()
        assert actuator.initial_values is not None
        v0, w0 = actuator.initial_values
        # the signals since event time self._since, in local time s = t − self._since
        self._since = Fraction(0)
        self._lin = PiecewisePolynomial.constant(v0)
        self._omega = PiecewisePolynomial.constant(w0)
        self._path = UnicyclePath(self._lin, self._omega.integral(0))
        self._target: Any = actuator.initial_cmd
        self.commands: deque[tuple[Fraction, Polar2D[Fraction]]] = deque(maxlen=COMMANDS_KEPT)
        self.command_count = 0
        self._odom = bind(ODOM, odom, odometry_sample(pose_covariance=pose_covariance))
        self._twist = bind(TWIST_IN, cmd_vel, twist_polar2d())
        transport.advertise(self._odom)
        transport.subscribe(self._twist, self._on_twist)
        self._period_ns = round(NS_PER_S / Fraction(rate_hz))
        self._sched = Scheduler(transport.now_ns, spin_ns=0, name="roscert-simrobot")
        self._next = transport.now_ns()
        self._sched.call_at(self._next, self._tick)

    @property
    def current_signals(self) -> tuple[Fraction, PiecewisePolynomial, PiecewisePolynomial]:
        """``(tm, lin, omega)``: the event time ``tm`` (seconds) of the last new command and the
        linear (m/s) and angular (rad/s) velocity signals from then on, in local time
        ``s = t − tm``."""
        with self._lock:
            return self._since, self._lin, self._omega

    def _on_twist(self, data: RosData, info: ReceiveInfo) -> None:
        cmd = self._twist.from_ros(data)
        tm = self.clock.to_time(info.arrival_ns)
        with self._lock:
            if cmd == self._target:
                return  # a keep-alive repeat, not a new command
            k = self.command_count
            tm = max(tm, self._since)  # arrivals are monotonic; never rewrite the past
            s = tm - self._since
            before = [self._lin(s), self._omega(s)]
            phases = self.actuator.phases_for(tm, None, cmd, before)
            names = self.actuator.signals
            lin_tail = self.plant.actuate(("cmd", k, names[0]), names[0], phases[names[0]],
                                          before[0])
            om_tail = self.plant.actuate(("cmd", k, names[1]), names[1], phases[names[1]],
                                         before[1])
            # restart the local signals at tm from the pose there (heading exact)
            xs, ys = self._path.at_float([float(s)])
            heading = self._path.heading(s)
            self._lin, self._omega = _from(lin_tail, tm), _from(om_tail, tm)
            self._path = UnicyclePath(self._lin, self._omega.integral(heading),
                                      float_to_rational(float(xs[0])),
                                      float_to_rational(float(ys[0])))
            self._since = tm
            self._target = cmd
            self.commands.append((tm, cmd))
            self.command_count += 1

    def pose_at(self, t: Fraction) -> OdomSample:
        """The plant's state at event time ``t`` (heading and velocities exact, position from
        float64 evaluation converted exactly). A ``t`` before the last new command (a tick racing
        a command's arrival) is evaluated at that command's time."""
        with self._lock:
            since, path, lin, om = self._since, self._path, self._lin, self._omega
        s = max(t - since, Fraction(0))
        xs, ys = path.at_float([float(s)])
        return OdomSample(float_to_rational(float(xs[0])), float_to_rational(float(ys[0])),
                          path.heading(s), lin(s), om(s), time.time_ns())

    def _tick(self, now: int) -> None:
        s = self.pose_at(self.clock.to_time(now))
        self.transport.publish(self._odom, self._odom.to_ros(s))
        self._next += self._period_ns
        if self._sched.running:
            self._sched.call_at(max(self._next, now + 1), self._tick)

    def close(self) -> None:
        self._sched.stop()
