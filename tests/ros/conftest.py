"""Fixtures of the ROS tests (the session roscore is in the root conftest.py).

Live runs use :func:`run_params`, the iCreate defaults with network and timing assumptions sized
for a loaded CI machine: a 2-core machine shared by several test runs delivered rclpy messages in
up to 31 ms and held a goal 20 ms in the controller's inbox, beyond the default bound of 10 ms —
the monitor then rightly voided the run. The certificates are made for these parameters."""

from __future__ import annotations

import dataclasses
import json
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest


def _params() -> Any:
    from roscert.robots.icreate import DEFAULT_PARAMS

    # delivery within [0, 200] ms, sends within 50 ms of nominal; delayLargeEnough still holds
    # (delay 1 s > reacTime + 2 (sendTimeAcc + delivDelayVar) = 0.4 s)
    return dataclasses.replace(DEFAULT_PARAMS, expected_deliv_delay=Fraction(1, 10),
                               deliv_delay_var=Fraction(1, 10), send_time_acc=Fraction(1, 20))


@pytest.fixture(scope="session")
def run_params(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The live runs' parameter file (module notes), for ``roscert run --params``."""
    from roscert.robots.icreate import params_toml

    path = tmp_path_factory.mktemp("params") / "loaded.toml"
    path.write_text(params_toml(_params()))
    return path


@pytest.fixture(scope="session")
def cert_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A proved iCreate certificate for the target (1/5, 1/5) with :func:`run_params` (its
    program takes about 5.5 s to the rest instant)."""
    from roscert.robots.icreate import certify_target

    cert = certify_target((Fraction(1, 5), Fraction(1, 5)), _params())
    assert cert.label == "proved"
    path = tmp_path_factory.mktemp("cert") / "cert.json"
    path.write_text(json.dumps(cert.to_json(digits=9)))
    return path


@pytest.fixture(scope="session")
def rest_box(cert_file: Path) -> dict[str, tuple[Fraction, Fraction]]:
    """:func:`cert_file`'s rest box (world x, y, theta), exact."""
    exact = json.loads(cert_file.read_text())["final_box"]["exact"]
    return {c: (Fraction(exact[c][0]), Fraction(exact[c][1])) for c in ("x", "y", "theta")}


@pytest.fixture(scope="session")
def region_cert_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A proved iCreate region certificate with :func:`run_params` for the targets x in
    [1/4, 3/10], y in [3/20, 1/5] (several seconds to make here)."""
    from roscert.robots.icreate import certify_region

    cert = certify_region(Fraction(1, 4), Fraction(3, 10), Fraction(3, 20), Fraction(1, 5),
                          _params())
    assert cert.label == "proved"
    path = tmp_path_factory.mktemp("region") / "region.json"
    path.write_text(json.dumps(cert.to_json()))
    return path
