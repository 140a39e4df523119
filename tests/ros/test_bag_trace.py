"""Recorded runs as traces: bags (all three formats) carry the trace and the odometry on the
trace's clock; and end to end on a real roscore, ``roscert run icreate --ros1 --sim-robot``
records a trace and a bag that ``roscert check-trace`` finds **checked** against the certificate,
while each mutation (a late receive, a changed handler output, a final pose outside the box) is
named."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from fractions import Fraction as F
from pathlib import Path
from typing import Any

import pytest

from roscert.errors import InputError
from roscert.geometry import Polar2D
from roscert.loe import Event, Message, Trace, read_jsonl, write_jsonl
from roscert.robots.icreate import (
    DEFAULT_PARAMS,
    MOVABLEBASE,
    SWNODE,
    TARGETPOS,
    certify_target,
    params_toml,
    sim_odometry,
)
from roscert.ros import (
    BagMessage,
    OdomSample,
    bag_run,
    read_odometry_jsonl,
    read_run,
    trace_bag_messages,
    write_bag,
    write_odometry_jsonl,
)
from roscert.ros._convert import bind, odometry_sample, pose_stamped_cart2d
from roscert.ros._ros1 import Ros1Transport

EPOCH = 1_700_000_000_123_456_789  # a wall-clock reading, ns


def _sim() -> tuple[Trace, list[tuple[F, OdomSample]]]:
    cert = certify_target((F(1, 5), F(1, 5)))
    assert cert.witness is not None
    ex = cert.witness.execution
    return ex.trace, sim_odometry(ex, rate_hz=5)


@pytest.mark.parametrize("name", ["run.bag", "run.mcap", "run_rosbag2"])
def test_bag_carries_the_trace_and_odometry_exactly(tmp_path: Path, name: str) -> None:
    trace, odom = _sim()
    codec = odometry_sample()
    # odometry as a robot publishes it: header stamps on the wall clock, floats on the wire
    wire = [BagMessage("/odom", "nav_msgs/Odometry", EPOCH + round(t * 10**9),
                       codec.to_ros(dataclasses.replace(s, stamp_ns=EPOCH + round(t * 10**9))))
            for t, s in odom]
    early = dataclasses.replace(odom[0][1], stamp_ns=EPOCH - 1)  # before the run: left out
    wire.append(BagMessage("/odom", "nav_msgs/Odometry", EPOCH - 1, codec.to_ros(early)))
    path = tmp_path / name
    write_bag(path, [*wire, *trace_bag_messages(trace, EPOCH)])
    run = bag_run(path)
    assert run.trace == trace
    assert [t for t, _ in run.odometry] == [t for t, _ in odom]
    for (_, got), (_, want) in zip(run.odometry, odom, strict=True):
        # positions cross the wire as float64: exact binary values of the rationals
        assert got.x == F(float(want.x)) and got.y == F(float(want.y))
        assert got.v == F(float(want.v)) and got.omega == F(float(want.omega))
    assert read_run(path).trace == trace


def test_bag_without_trace_topic_is_bad_input(tmp_path: Path) -> None:
    p = tmp_path / "plain.bag"
    write_bag(p, [BagMessage("/x", "std_msgs/String", EPOCH, {"data": "hi"})])
    with pytest.raises(InputError) as e:
        bag_run(p)
    assert "/roscert/trace" in str(e.value)
    q = tmp_path / "badhead.mcap"
    write_bag(q, [BagMessage("/roscert/trace", "std_msgs/String", EPOCH, {"data": "{}"})])
    with pytest.raises(InputError, match="trace header"):
        bag_run(q)


def test_jsonl_run_reads_its_odometry_beside_it(tmp_path: Path) -> None:
    trace, odom = _sim()
    write_jsonl(trace, tmp_path / "r.jsonl")
    assert read_run(tmp_path / "r.jsonl").odometry == ()
    write_odometry_jsonl(odom, tmp_path / "r.odom.jsonl")
    run = read_run(tmp_path / "r.jsonl")
    assert run.trace == trace and list(run.odometry) == odom
    with pytest.raises(InputError):
        read_run(tmp_path / "r.jsonl", odometry=tmp_path / "missing.jsonl")


# -- end to end on a real roscore -------------------------------------------------------------

# The run uses the certificate's parameters with timing assumptions loose enough for this shared
# 2-core machine (50 ms send accuracy, 0–50 ms delivery): the check must be able to pass here.
PARAMS = DEFAULT_PARAMS.replace(send_time_acc=F(1, 20), expected_deliv_delay=F(1, 40),
                                deliv_delay_var=F(1, 40))


def _check(*args: str) -> tuple[int, dict[str, Any]]:
    r = subprocess.run([sys.executable, "-m", "roscert", "check-trace", *args, "--json"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode in (0, 1), r.stderr
    return r.returncode, json.loads(r.stdout)


def _failed(data: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    return {c["name"]: c["findings"] for c in data["checks"] if not c["passed"]}


@pytest.mark.ros
def test_live_run_checks_against_its_certificate(ros1: Ros1Transport, tmp_path: Path) -> None:
    params_file = tmp_path / "params.toml"
    params_file.write_text(params_toml(PARAMS))
    cert = certify_target((F(1, 5), F(1, 5)), PARAMS)
    cert_file = tmp_path / "cert.json"
    cert_file.write_text(json.dumps(cert.to_json()))
    trace_file, bag = tmp_path / "run.jsonl", tmp_path / "run.bag"
    run = subprocess.Popen([sys.executable, "-m", "roscert", "run", "icreate", "--ros1",
                            "--sim-robot", "--params", str(params_file), "--duration", "7",
                            "--trace", str(trace_file), "--record", str(bag)],
                           text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           env=dict(os.environ))
    try:
        assert run.stdout is not None and "running" in run.stdout.readline()
        goal = bind(TARGETPOS, "/move_base_simple/goal", pose_stamped_cart2d())
        ros1.advertise(goal)
        assert ros1.wait_for_subscribers(goal, 1, 10.0)
        ros1.publish(goal, goal.to_ros(cert.target))
        out, err = run.communicate(timeout=40)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert run.returncode == 0, out + err

    # the trace with its odometry, and the bag converted to the same trace: both checked
    rc, data = _check(str(trace_file), "--cert", str(cert_file))
    assert rc == 0 and data["label"] == "checked", _failed(data)
    assert all(c["checked"] > 0 for c in data["checks"])
    rc, data = _check(str(bag), "--cert", str(cert_file))
    assert rc == 0 and data["label"] == "checked", _failed(data)
    assert bag_run(bag).trace == read_jsonl(trace_file)

    trace = read_jsonl(trace_file)
    sends = {e.ref: e for e in trace.at(SWNODE)}
    odom_file = tmp_path / "run.odom.jsonl"

    def mutated(name: str, fn: Any) -> str:
        p = tmp_path / f"{name}.jsonl"
        write_jsonl(Trace(fn(e) for e in trace), p)
        return str(p)

    # 1. the robot's receipt of the drive command delayed 5 ms beyond the network bound
    hi = PARAMS.expected_deliv_delay + PARAMS.deliv_delay_var

    def late(e: Event) -> Event:
        if e.loc == MOVABLEBASE and e.index == 2 and e.cause is not None:
            return dataclasses.replace(e, time=sends[e.cause].time + hi + F(5, 1000))
        return e

    rc, data = _check(mutated("late", late), "--cert", str(cert_file), "--odometry",
                      str(odom_file))
    f = _failed(data)
    assert rc == 1 and [MOVABLEBASE, 2] in f["accDelDelay"][0]["events"]
    assert F(f["accDelDelay"][0]["excess"]) == F(5, 1000)

    # 2. the controller sent (and the robot received) another stop delay than certified
    def changed(e: Event) -> Event:
        if e.loc == SWNODE and e.index == 4:
            return dataclasses.replace(e, message=Message(e.message.topic, Polar2D(F(0), F(1)),
                                                          e.message.header))
        if e.loc == MOVABLEBASE and e.index == 3:
            return dataclasses.replace(e, message=Message(e.message.topic, Polar2D(F(0), F(1)),
                                                          e.message.header))
        return e

    rc, data = _check(mutated("changed", changed), "--cert", str(cert_file), "--odometry",
                      str(odom_file))
    f = _failed(data)
    assert rc == 1 and f["handlerOutput"][0]["events"] == [[SWNODE, 0], [SWNODE, 4]]

    # 3. the final pose outside the proved box (odometry moved 5 cm along y at rest)
    y_hi = F(cert.to_json()["final_box"]["exact"]["y"][1])
    t_rest = trace.at(MOVABLEBASE)[3].time + PARAMS.reac_time
    odom = read_odometry_jsonl(odom_file)
    moved = tmp_path / "moved.odom.jsonl"
    write_odometry_jsonl([(t, dataclasses.replace(s, y=y_hi + F(5, 100)) if t > t_rest else s)
                          for t, s in odom], moved)
    rc, data = _check(str(trace_file), "--cert", str(cert_file), "--odometry", str(moved))
    f = _failed(data)
    assert rc == 1 and list(f) == ["property"] and "have y outside" in f["property"][0]["reason"]
