"""Fixtures of the ROS tests (the session roscore is in the root conftest.py)."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def cert_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A proved iCreate certificate for the target (1/5, 1/5) with the default parameters (its
    program takes about 5.5 s to the rest instant)."""
    from roscert.robots.icreate import certify_target

    cert = certify_target((Fraction(1, 5), Fraction(1, 5)))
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
    """A proved iCreate region certificate for the targets x in [1/4, 3/10], y in [3/20, 1/5]
    (about 6 s to make here)."""
    from roscert.robots.icreate import certify_region

    cert = certify_region(Fraction(1, 4), Fraction(3, 10), Fraction(3, 20), Fraction(1, 5))
    path = tmp_path_factory.mktemp("region") / "region.json"
    path.write_text(json.dumps(cert.to_json()))
    return path
