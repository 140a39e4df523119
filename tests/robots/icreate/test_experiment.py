"""The paper's experiment (spec §5): docs/experiments.md matches a fresh computation, and the
claims it makes (which measured points lie in which box) hold."""

from __future__ import annotations

import functools
from fractions import Fraction as Q
from pathlib import Path

import mpmath
import pytest

from roscert.errors import InputError
from roscert.robots.icreate import (
    MEASURED,
    PARAMETER_SETS,
    ExperimentRow,
    experiment_markdown,
    experiment_results,
    generated_block,
    write_experiments_doc,
)

DOC = Path(__file__).resolve().parents[3] / "docs" / "experiments.md"


@functools.cache
def results() -> dict[str, list[ExperimentRow]]:
    return experiment_results()


def test_the_document_is_current() -> None:
    """If this fails, regenerate: write_experiments_doc("docs/experiments.md")."""
    assert generated_block(DOC.read_text(encoding="utf-8")) == experiment_markdown(results())


def test_the_claims() -> None:
    res = results()
    assert list(res) == list(PARAMETER_SETS) == ["defaults", "timing errors only"]
    assert [r.target for r in res["defaults"]] == [t for t, _ in MEASURED]
    for r in res["defaults"]:
        assert r.certificate.label == "proved" and r.campaign.ok
        assert r.inside_rest and r.inside_paper, r.target
        assert r.delay_invariant
    timing = {r.target: r for r in res["timing errors only"]}
    assert all(r.inside_rest for r in timing.values())
    outside = timing[(Q(-1), Q(-1))]
    assert not outside.inside_paper and outside.in_paper_box == {"x": True, "y": True,
                                                                 "xp": False, "yp": True}
    assert timing[(Q(1), Q(1))].inside_paper and timing[(Q(-1), Q(1))].inside_paper
    # the measured point against the boxes, recomputed here with mpmath (independent of arb)
    with mpmath.workdps(40):
        xp = (mpmath.mpf(-1) * mpmath.mpf("-1.02") + mpmath.mpf(-1) * mpmath.mpf("-0.99")) \
            / mpmath.sqrt(2)
        lo, hi = outside.measured_frame[0]
        assert hi - lo < Q(1, 10**30)
        assert mpmath.mpf(lo.numerator) / lo.denominator <= xp <= \
            mpmath.mpf(hi.numerator) / hi.denominator
        paper_hi = outside.certificate.paper_box.xp.hi
        rest_hi = outside.certificate.final_box.xp.hi
        assert mpmath.mpf(paper_hi.numerator) / paper_hi.denominator < xp
        assert xp < mpmath.mpf(rest_hi.numerator) / rest_hi.denominator


def test_rewriting_keeps_the_hand_written_text(tmp_path: Path) -> None:
    text = DOC.read_text(encoding="utf-8")
    block = generated_block(text)
    stale = text.replace(block, "| stale | table |\n")
    f = tmp_path / "experiments.md"
    f.write_text(stale, encoding="utf-8")
    assert generated_block(stale) != experiment_markdown(results())
    assert write_experiments_doc(f, results()) == block
    assert f.read_text(encoding="utf-8") == text
    with pytest.raises(InputError):
        generated_block("no markers here")
