"""A real ROS 1 master (``roscore``) on loopback, started and stopped by PID: what the ROS tests,
the benchmarks and the fault campaign run against (never a mock)."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import time
import xmlrpc.client
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from roscert.errors import InputError, RoscertError
from roscert.ros._ros1 import _PROBE_TIMEOUT, _TimeoutTransport


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now (the OS's choice)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def master_ready(uri: str) -> bool:
    """Whether the master at ``uri`` answers and ``/rosout`` has registered with it (``roscore``
    is then fully up: nodes started now log and find each other). Each probe waits at most
    0.5 s."""
    proxy = xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(_PROBE_TIMEOUT))
    try:
        reply: Any = proxy.getSystemState("/roscert_probe")
        code, _, state = reply
        return bool(code == 1 and any(name == "/rosout" for name, _ in state[1]))
    except (OSError, xmlrpc.client.Error, ValueError, TypeError):
        return False


def _listening(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(_PROBE_TIMEOUT)
        return s.connect_ex(("127.0.0.1", port)) == 0


def _launched_under(log_dir: Path) -> list[int]:
    """PIDs of processes roslaunch started with a log file under ``log_dir`` (its
    ``__log:=<log_dir>/…`` argument); Linux ``/proc``."""
    prefix = f"__log:={log_dir}/".encode()
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:  # gone meanwhile, or not ours to read
            continue
        if any(arg.startswith(prefix) for arg in argv):
            pids.append(int(entry.name))
    return pids


def _terminate(pids: list[int], grace: float = 5.0) -> None:
    """SIGTERM ``pids``, then SIGKILL those still alive after ``grace`` seconds."""
    def alive(pid: int) -> bool:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        # a zombie (exited, not yet reaped by its new parent) counts as gone
        try:
            return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
        except (OSError, IndexError):
            return False

    for pid in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, signal.SIGTERM)
    deadline = time.monotonic() + grace
    while any(alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    for pid in pids:
        if alive(pid):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGKILL)


class RosMaster:
    """``roscore -p PORT`` on 127.0.0.1 (a free port unless ``port`` is given), its files under
    ``home``. :meth:`start` exports ``ROS_MASTER_URI``, ``ROS_IP``, ``ROS_HOME`` and
    ``ROS_LOG_DIR`` for this process and its children and returns once ``/rosout`` has
    registered (at most ``timeout`` seconds); :meth:`stop` sends SIGINT to its process group, then
    SIGKILL after 10 s. A context manager; the roscore's output is kept in ``home/roscore.out``."""

    def __init__(self, home: str | Path, port: int | None = None, timeout: float = 20.0) -> None:
        if port is not None and (type(port) is not int or not 1 <= port <= 65535):
            raise InputError(f"port must be an integer in 1..65535, got {port!r}", field="port",
                             allowed="1..65535 or None (a free port)")
        if not timeout > 0:
            raise InputError(f"timeout must be > 0 s, got {timeout!r}", field="timeout",
                             allowed="> 0 seconds")
        self.home = Path(home).absolute()  # the log paths it is recognised by are absolute
        self.port = port if port is not None else free_port()
        self.uri = f"http://127.0.0.1:{self.port}"
        self.timeout = timeout
        self._proc: subprocess.Popen[bytes] | None = None
        self._log: IO[bytes] | None = None

    @property
    def pid(self) -> int | None:
        """The roscore process's PID while it runs."""
        return self._proc.pid if self._proc is not None else None

    def start(self) -> str:
        """Start roscore and wait until it is up; returns the master URI."""
        exe = shutil.which("roscore")
        if exe is None:
            raise RoscertError("roscore is not installed (Debian: apt-get install ros-core "
                               "python3-rospy)", field="roscore", allowed="an installed roscore")
        if _listening(self.port):  # roscore would exit, and the other master would answer
            raise RoscertError(f"port {self.port} on 127.0.0.1 is in use (another master?)",
                               field="port", allowed="a free port (None picks one)")
        self.home.mkdir(parents=True, exist_ok=True)
        env = {"ROS_MASTER_URI": self.uri, "ROS_IP": "127.0.0.1", "ROS_HOME": str(self.home),
               "ROS_LOG_DIR": str(self.home / "log")}
        os.environ.update(env)
        os.environ.pop("ROS_HOSTNAME", None)  # it would override ROS_IP in what nodes advertise
        self._log = open(self.home / "roscore.out", "wb")  # noqa: SIM115 — closed by stop()
        self._proc = subprocess.Popen([exe, "-p", str(self.port)], stdout=self._log,
                                      stderr=subprocess.STDOUT, env={**os.environ, **env},
                                      start_new_session=True)
        deadline = time.monotonic() + self.timeout
        while not (master_ready(self.uri) and self._proc.poll() is None):
            if self._proc.poll() is not None or time.monotonic() > deadline:
                out = (self.home / "roscore.out").read_text(errors="replace")[-2000:]
                self.stop()
                raise RoscertError(f"roscore did not come up on {self.uri} within "
                                   f"{self.timeout:g} s: {' '.join(out.split())}",
                                   field="roscore", allowed="a roscore that starts")
            time.sleep(0.05)
        return self.uri

    def stop(self) -> None:
        """Stop roscore and everything it started; idempotent. roslaunch starts ``rosmaster``
        and ``rosout`` in sessions of their own and stops them on SIGINT, except when the SIGINT
        lands while it is still starting (a start timeout): then they would live on, so what is
        left of them afterwards — processes logging under this master's ``home/log`` — is
        terminated too."""
        proc, self._proc = self._proc, None
        if proc is not None and proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGINT)
                proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(5)
            except ProcessLookupError:
                pass
        if proc is not None:
            _terminate(_launched_under(self.home / "log"))
        if self._log is not None:
            self._log.close()
            self._log = None

    def __enter__(self) -> RosMaster:
        self.start()
        return self

    def __exit__(self, et: type[BaseException] | None, ev: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()
