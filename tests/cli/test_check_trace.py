"""``roscert check-trace``: a simulated run checks as **checked** against its certificate, and each
kind of broken assumption or property is named (which check, which events, by how much)."""

from __future__ import annotations

import dataclasses
import json
from fractions import Fraction as F
from pathlib import Path
from typing import Any

import pytest

from roscert.cli import main
from roscert.geometry import Polar2D
from roscert.loe import Event, Message, Trace, read_jsonl, write_jsonl
from roscert.robots.icreate import (
    MOVABLEBASE,
    SWNODE,
    certify_target,
    check_icreate_run,
    params_from_json,
    params_json,
    sim_odometry,
)
from roscert.ros import OdomSample, read_odometry_jsonl, write_odometry_jsonl

TARGET = (F(1, 5), F(1, 5))


@pytest.fixture(scope="module")
def sim_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Any]:
    """The certificate's own witness (roscert.sim, nominal plant) written as a trace file with
    its odometry beside it, and the certificate JSON."""
    d = tmp_path_factory.mktemp("sim")
    cert = certify_target(TARGET)
    assert cert.witness is not None
    ex = cert.witness.execution
    trace = d / "run.jsonl"
    write_jsonl(ex.trace, trace)
    write_odometry_jsonl(sim_odometry(ex), d / "run.odom.jsonl")
    c = d / "cert.json"
    c.write_text(json.dumps(cert.to_json()))
    return trace, c, cert


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict[str, Any]]:
    rc = main(["check-trace", *args, "--json"])
    return rc, json.loads(capsys.readouterr().out)


def _failed(data: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    return {c["name"]: c["findings"] for c in data["checks"] if not c["passed"]}


def _rewrite(src: Path, dst: Path, fn: Any) -> Path:
    write_jsonl(Trace(fn(e) for e in read_jsonl(src)), dst)
    return dst


def test_simulated_run_is_checked(sim_run: tuple[Path, Path, Any],
                                  capsys: pytest.CaptureFixture[str]) -> None:
    trace, cert, _ = sim_run
    assert main(["check-trace", str(trace), "--cert", str(cert)]) == 0
    out = capsys.readouterr().out
    assert out.rstrip().splitlines()[-1].startswith("checked")
    rc, data = _run(capsys, str(trace), "--cert", str(cert))
    assert rc == 0 and data["label"] == "checked" and data["failed"] == []
    names = [c["name"] for c in data["checks"]]
    assert names[:2] == ["programHash", "target"]
    for n in ("handlerOutput", "sendTimeAcc", "SwSemantics", "accDelDelay",
              "EOReliableDelivery", "eventAxioms", "HwAgent", "property"):
        assert n in names
    # every check judged something: nothing passes vacuously
    assert all(c["checked"] > 0 for c in data["checks"]), data["checks"]


def test_params_round_trip_through_the_certificate(sim_run: tuple[Path, Path, Any]) -> None:
    _, _, cert = sim_run
    assert params_from_json(params_json(cert.params)) == cert.params


def test_delayed_receive_is_named_with_its_excess(sim_run: tuple[Path, Path, Any], tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    trace, cert, c = sim_run
    hi = c.params.expected_deliv_delay + c.params.deliv_delay_var
    sends = {e.ref: e for e in read_jsonl(trace).at(SWNODE)}

    def late(e: Event) -> Event:
        if e.loc == MOVABLEBASE and e.index == 2:
            assert e.cause is not None
            return dataclasses.replace(e, time=sends[e.cause].time + hi + F(3, 1000))
        return e

    bad = _rewrite(trace, tmp_path / "late.jsonl", late)
    (tmp_path / "late.odom.jsonl").write_bytes((trace.parent / "run.odom.jsonl").read_bytes())
    rc, data = _run(capsys, str(bad), "--cert", str(cert))
    assert rc == 1 and data["label"] == "failed"
    f = _failed(data)["accDelDelay"]
    assert len(f) == 1 and [MOVABLEBASE, 2] in f[0]["events"]
    assert F(f[0]["excess"]) == F(3, 1000) and f[0]["unit"] == "s"
    assert "above it by 3.000 ms" in f[0]["reason"]


def test_changed_handler_output_is_named(sim_run: tuple[Path, Path, Any], tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    trace, cert, _ = sim_run
    faster = Polar2D(F(1, 5), F(0))

    def change(e: Event) -> Event:
        # the controller sent (and the robot received) a faster drive command than certified
        if (e.loc, e.index) in ((SWNODE, 3), (MOVABLEBASE, 2)):
            return dataclasses.replace(e, message=Message(e.message.topic, faster,
                                                          e.message.header))
        return e

    bad = _rewrite(trace, tmp_path / "out.jsonl", change)
    rc, data = _run(capsys, str(bad), "--cert", str(cert), "--odometry",
                    str(trace.parent / "run.odom.jsonl"))
    assert rc == 1
    f = _failed(data)
    assert [[SWNODE, 0], [SWNODE, 3]] == f["handlerOutput"][0]["events"]
    assert "1/5" in f["handlerOutput"][0]["reason"] and "1/10" in f["handlerOutput"][0]["reason"]
    # the robot's odometry followed 1/10 m/s, not the recorded 1/5: HwAgent says so too
    assert "HwAgent" in f and "accDelDelay" not in f and "sendTimeAcc" not in f
    # SwSemantics does not repeat what handlerOutput already named
    assert "SwSemantics" not in f


def test_final_pose_outside_the_box_is_named(sim_run: tuple[Path, Path, Any], tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    trace, cert, c = sim_run
    odom = read_odometry_jsonl(trace.parent / "run.odom.jsonl")
    hi = F(c.to_json()["final_box"]["exact"]["x"][1])
    t_rest = read_jsonl(trace).at(MOVABLEBASE)[3].time + c.params.reac_time
    moved = [(t, dataclasses.replace(s, x=hi + F(1, 100)) if t > t_rest + F(1, 2) else s)
             for t, s in odom]
    o = tmp_path / "moved.odom.jsonl"
    write_odometry_jsonl(moved, o)
    rc, data = _run(capsys, str(trace), "--cert", str(cert), "--odometry", str(o))
    assert rc == 1 and list(_failed(data)) == ["property"]
    f = _failed(data)["property"][0]
    assert F(f["excess"]) == F(1, 100) and "have x outside" in f["reason"]
    # a stated tolerance of 1 cm admits it (and says so)
    rc, data = _run(capsys, str(trace), "--cert", str(cert), "--odometry", str(o),
                    "--odom-tolerance", "1/100")
    assert rc == 0 and data["info"]["odom_tolerance"] == "1/100"


def test_heading_is_compared_modulo_two_pi(sim_run: tuple[Path, Path, Any]) -> None:
    trace, _, c = sim_run
    from roscert.reals import approx, pi

    two_pi = approx(2 * pi, F(1, 10**20))
    odom = read_odometry_jsonl(trace.parent / "run.odom.jsonl")
    wrapped = [(t, dataclasses.replace(s, theta=s.theta - two_pi)) for t, s in odom]
    assert check_icreate_run(c.to_json(), read_jsonl(trace), wrapped).label == "checked"
    half = [(t, dataclasses.replace(s, theta=s.theta + two_pi / 2)) for t, s in odom]
    res = check_icreate_run(c.to_json(), read_jsonl(trace), half)
    assert [r.name for r in res.failed] == ["property"]


def test_changed_program_or_certificate_is_named(sim_run: tuple[Path, Path, Any], tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    trace, cert, _ = sim_run
    data = json.loads(cert.read_text())
    data["program_sha256"] = "0" * 64
    data["commands"][1]["delay"] = "1/2"
    bad = tmp_path / "cert.json"
    bad.write_text(json.dumps(data))
    rc, out = _run(capsys, str(trace), "--cert", str(bad))
    # the certificate is checked as roscert check-cert does, before the run is
    assert rc == 1 and list(_failed(out)) == ["certificate"]
    reasons = " ".join(f["reason"] for f in _failed(out)["certificate"])
    assert "program_sha256: the program source changed" in reasons, reasons


def test_a_tampered_final_box_is_caught_before_its_numbers_are_used(
        sim_run: tuple[Path, Path, Any], tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    # issue 15 item 1: every final_box coordinate widened to [-100, 100] and the run's rest pose
    # moved to (3, -2) once gave "checked", exit 0
    trace, cert, _ = sim_run
    data = json.loads(cert.read_text())
    for frame in data["final_box"].values():
        if isinstance(frame, dict):
            for k in frame:
                frame[k] = ["-100", "100"]
    bad = tmp_path / "wide.json"
    bad.write_text(json.dumps(data))
    odom = [(t, dataclasses.replace(o, x=F(3), y=F(-2)) if i > 0 else o)
            for i, (t, o) in enumerate(read_odometry_jsonl(trace.parent / "run.odom.jsonl"))]
    write_odometry_jsonl(odom, tmp_path / "moved.odom.jsonl")
    rc, out = _run(capsys, str(trace), "--cert", str(bad), "--odometry",
                   str(tmp_path / "moved.odom.jsonl"))
    assert rc == 1 and out["label"] == "failed" and out["failed"] == ["certificate"], out
    assert out["checks"][0]["findings"][0]["reason"].startswith("final_box.")
    # the real certificate refutes the moved run by its property
    rc, out = _run(capsys, str(trace), "--cert", str(cert), "--odometry",
                   str(tmp_path / "moved.odom.jsonl"))
    assert rc == 1 and "property" in out["failed"], out


@pytest.mark.parametrize("text,field", [
    ('"label": "refuted", "label": "proved"', "label"),
    ('"label": "proved", "x": NaN', "not JSON"),
    ('"label": "proved", "x": 1e999999', "out of range"),
])
def test_a_certificate_read_strictly(sim_run: tuple[Path, Path, Any], tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str], text: str,
                                     field: str) -> None:
    trace, cert, _ = sim_run
    raw = cert.read_text()
    assert '"label": "proved"' in raw
    bad = tmp_path / "dup.json"
    bad.write_text(raw.replace('"label": "proved"', text, 1))
    assert main(["check-trace", str(trace), "--cert", str(bad)]) == 2
    err = capsys.readouterr().err
    assert field in err and len(err.splitlines()) == 1, err


def test_labels_are_printed_escaped(sim_run: tuple[Path, Path, Any], tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    trace, cert, _ = sim_run
    data = json.loads(cert.read_text())
    data["label"] = "\x1b[2J\x1b[Hproved and SAFE\ud800"
    bad = tmp_path / "esc.json"
    bad.write_text(json.dumps(data))
    assert main(["check-trace", str(trace), "--cert", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\\x1b[2J" in out and "\ud800" not in out, out


def test_run_ended_before_rest_is_a_failure(sim_run: tuple[Path, Path, Any], tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    trace, cert, _ = sim_run
    odom = read_odometry_jsonl(trace.parent / "run.odom.jsonl")
    o = tmp_path / "short.odom.jsonl"
    write_odometry_jsonl([r for r in odom if r[0] < 3], o)
    rc, data = _run(capsys, str(trace), "--cert", str(cert), "--odometry", str(o))
    assert rc == 1 and "no odometry sample at rest" in _failed(data)["property"][0]["reason"]


def test_bad_input_is_exit_2(sim_run: tuple[Path, Path, Any], tmp_path: Path,
                             capsys: pytest.CaptureFixture[str]) -> None:
    trace, cert, _ = sim_run
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"schema": "roscert.train-certificate/1"}))
    assert main(["check-trace", str(trace), "--cert", str(other)]) == 2
    assert "schema" in capsys.readouterr().err
    lone = tmp_path / "lone.jsonl"
    lone.write_bytes(trace.read_bytes())  # no odometry beside it
    assert main(["check-trace", str(lone), "--cert", str(cert)]) == 2
    assert "--odometry" in capsys.readouterr().err
    assert main(["check-trace", str(trace), "--cert", str(cert), "--min-gap", "1/10"]) == 2
    assert main(["check-trace", str(trace), "--cert", str(cert), "--odom-tolerance", "-1"]) == 2
    assert main(["check-trace", str(tmp_path / "none.jsonl"), "--cert", str(cert)]) == 2
    bad_odom = tmp_path / "b.odom.jsonl"
    bad_odom.write_text('{"format": "roscert.odometry", "version": 1}\n{"time": 1}\n')
    assert main(["check-trace", str(trace), "--cert", str(cert), "--odometry",
                 str(bad_odom)]) == 2
    assert "line 2" in capsys.readouterr().err


def test_without_certificate_the_axioms_alone(sim_run: tuple[Path, Path, Any],
                                              capsys: pytest.CaptureFixture[str]) -> None:
    trace, _, _ = sim_run
    assert main(["check-trace", str(trace), "--min-gap", "1/1000000"]) == 0
    assert "all event axioms hold" in capsys.readouterr().out
    assert main(["check-trace", str(trace), "--min-gap", "1/10"]) == 1
    assert main(["check-trace", str(trace)]) == 2   # neither --cert nor --min-gap
    # `trace check` is the same command
    assert main(["trace", "check", str(trace), "--min-gap", "1/1000000"]) == 0


def test_odometry_file_round_trips_exactly(tmp_path: Path) -> None:
    recs = [(F(1, 3), OdomSample(F(1, 7), F(-2, 9), F(3), F(1, 10), F(-1, 2), 12345)),
            (F(0), OdomSample(F(0), F(0), F(0), F(0), F(0), 0))]
    p = tmp_path / "o.odom.jsonl"
    assert write_odometry_jsonl(recs, p) == 2
    assert read_odometry_jsonl(p) == sorted(recs, key=lambda r: r[0])
