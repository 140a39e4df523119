"""The vectorised campaign's runs reach the certificate page: their final positions, binned on a
fixed grid around the proved box at rest, are shaded in the trajectory plot."""

from __future__ import annotations

import base64
import io
import re
from pathlib import Path

import numpy as np
import pytest

from roscert.robots.icreate import (
    ICreateCertificate,
    certify_target,
    run_campaign,
    write_certificate_report,
)


@pytest.fixture(scope="module")
def cert() -> ICreateCertificate:
    return certify_target((1, 1))


def test_every_vectorised_run_is_binned(cert: ICreateCertificate) -> None:
    camp = run_campaign(cert, "random", 3000, seed=4, engine="vectorised")
    d = camp.density
    assert d is not None and d.runs == 3000
    # no run escaped the proved box, and the grid covers it with a margin: all runs are drawn
    assert camp.escapes == 0 and d.outside == 0 and int(d.counts.sum()) == 3000
    assert "3000 vectorised random runs" in d.name
    # the counts agree with the campaign's own observed spread: the occupied cells' X' range
    # lies within one cell of the observed extremes
    xp_lo, xp_hi = camp.extremes["rest"]["xp"]
    cell = (d.u_hi - d.u_lo) / d.counts.shape[0]
    used = np.nonzero(d.counts.sum(axis=1))[0]
    assert d.u_lo + used.min() * cell <= xp_lo + 1e-12
    assert d.u_lo + (used.max() + 1) * cell >= xp_hi - 1e-12
    assert xp_lo - (d.u_lo + used.min() * cell) < cell + 1e-12


def test_density_memory_does_not_grow_with_the_runs(cert: ICreateCertificate) -> None:
    small = run_campaign(cert, "random", 1000, seed=1, engine="vectorised").density
    big = run_campaign(cert, "random", 50_000, seed=1, engine="vectorised").density
    assert big.runs == 50_000 and big.outside == 0
    # the grid's counters are capped (240 × 240 int64 at most), whatever the campaign size
    assert small.nbytes <= big.nbytes <= 240 * 240 * 8


def test_the_page_shades_where_the_vectorised_runs_ended(cert: ICreateCertificate,
                                                         tmp_path: Path) -> None:
    from PIL import Image

    floats = run_campaign(cert, "adversarial", 2000, seed=0)
    page = write_certificate_report(tmp_path, cert, campaigns=(floats,))
    html = page.read_text(encoding="utf-8")
    assert "where the vectorised campaign&#x27;s runs ended (shaded)" in html
    found = re.search(r'data:image/png;base64,([^"]+)', html)
    assert found is not None
    png = base64.b64decode(found.group(1))
    colours = {c for _n, c in Image.open(io.BytesIO(png)).convert("RGB").getcolors(1 << 20)}
    # matplotlib's "Purples" at the densest cells (dark purple), blended at alpha 0.85
    assert any(r < 140 and b > 150 and g < 120 and b - g > 50 for r, g, b in colours)
    plain = write_certificate_report(tmp_path / "plain", cert)
    assert "shaded" not in plain.read_text(encoding="utf-8")
