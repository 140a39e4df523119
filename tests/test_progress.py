"""roscert._progress: a rich bar with an ETA on a terminal, silent otherwise."""

from __future__ import annotations

import io

import pytest

from roscert._progress import progress


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_silent_when_not_a_terminal() -> None:
    out = io.StringIO()
    with progress(10, "campaign", stream=out) as bar:
        bar.advance(4)
        bar.advance()
    assert not bar.enabled and bar.completed == 5
    assert out.getvalue() == ""


def test_silent_with_json_even_on_a_terminal() -> None:
    out = _Tty()
    with progress(3, "campaign", stream=out, json_output=True) as bar:
        bar.advance(3)
    assert not bar.enabled and out.getvalue() == ""


def test_terminal_shows_bar_count_and_eta() -> None:
    out = _Tty()
    with progress(8, "region proof", stream=out, unit="boxes") as bar:
        assert bar.enabled
        bar.advance(8)
        bar.describe("region proof (done)")
    text = out.getvalue()
    assert "region proof (done)" in text
    assert "8/8" in text and "boxes" in text and "ETA" in text


def test_a_growing_total_is_followed() -> None:
    # a branch-and-bound learns its total as boxes split
    out = _Tty()
    with progress(None, "certify region", stream=out, unit="boxes") as bar:
        bar.update(3, 8)
        bar.update(20, 40)
    assert (bar.completed, bar.total) == (20, 40)
    assert "20/40" in out.getvalue()


@pytest.mark.parametrize("columns", [40, 60, 100])
def test_counts_are_never_cut_on_a_narrow_terminal(columns: int,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """rich shrank every column on a narrow terminal, the count too ("411/50…"): the count and
    the times keep their width, the description is what gives way."""
    monkeypatch.setenv("COLUMNS", str(columns))
    buf = io.StringIO()
    with progress(50, "certify region: splitting sub-boxes", stream=buf, enabled=True,
                  unit="boxes") as bar:
        bar.update(411, 5000)
    last = buf.getvalue().split("\r")[-1]
    assert "411/5000" in last and "boxes" in last and "0:00:00" in last
    assert "certify region: splitting sub-boxes" in last or "…" in last
