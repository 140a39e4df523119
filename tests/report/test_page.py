import json
import os
import xml.etree.ElementTree as ET
from fractions import Fraction
from html.parser import HTMLParser
from pathlib import Path

import pytest

from roscert import _io as atomic_mod
from roscert.errors import InputError
from roscert.geometry import Polar2D
from roscert.report import (
    LABELS,
    CampaignSummary,
    NumberRow,
    PageData,
    Picture,
    PlotBox,
    Spread,
    render_html,
    write_report,
)

F = Fraction
EVIL = "<script>alert('x')</script>"
# a 1x1 PNG (signature, IHDR, IDAT, IEND)
TINY_PNG = bytes.fromhex(
    "89504e470d0a1a0a0000000d4948445200000001000000010806000000"
    "1f15c4890000000d49444154789c6360f8cf00000301010018dd8db00000000049454e44ae426082")
TINY_SVG = ('<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">'
            '<metadata><rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#"/>'
            '</metadata><rect width="5" height="5"/><text x="1" y="9">a &lt; b</text></svg>')


def page(**over: object) -> PageData:
    rest = PlotBox((F(69, 50), F(29, 20)), (F(-3, 100), F(3, 100)), instant="rest",
                   frame="target", target=(1, 1), name="final pose at rest", source="verify")
    base: dict[str, object] = dict(
        title="iCreate moveToLoc", label="proved", property="the robot ends near the target",
        program_name="icreate/" + EVIL, program_sha256="0123456789abcdef" * 4,
        params={EVIL: F(1, 2), "delRes": 1000, "motorPrec": Polar2D(F(1, 100), F(1, 50))},
        assumptions=["|delivery delay - 1/50| <= 1/100", EVIL],
        numbers=[rest.as_row(), NumberRow("pose at mt3", "mt3", "tested",
                                          (("x", (0.97, 1.01)), ("y", (0.98, 1.02))))],
        versions={"python-flint": "0.9.0", "z3": "4.15"}, seconds=1.5,
        pictures=[Picture("plot " + EVIL, TINY_PNG), Picture("diagram", TINY_SVG, "svg")],
        campaigns=[CampaignSummary(200, "adversarial " + EVIL,
                                   (Spread("X'", (1.39, 1.44), (F(69, 50), F(29, 20)), F(7, 5)),),
                                   seed=7)],
        notes=["the paper's box holds at mt3, not at rest"],
        created="2026-12-14T00:00:00+00:00",
        certificate={"schema_version": 1, "program": {"name": EVIL}},
    )
    base.update(over)
    return PageData(**base)  # type: ignore[arg-type]


class _Collect(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[str] = []
        self.text: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append(tag)

    def handle_data(self, data: str) -> None:
        self.text.append(data)


def test_user_strings_are_escaped_and_no_script_exists() -> None:
    html = render_html(page())
    assert "<script" not in html.lower()
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt;" in html
    p = _Collect()
    p.feed(html)
    assert "script" not in p.tags
    assert EVIL in "".join(p.text)  # shown as text, once decoded


def test_page_shows_label_sha_params_numbers_versions() -> None:
    html = render_html(page())
    assert "badge-proved" in html and "✔ PROVED" in html
    assert "0123456789abcdef" * 4 in html
    assert "delRes" in html and "1000" in html
    assert "(rad=1/100, theta=1/50)" in html
    # outward-rounded display of 69/50, 29/20; each end is one unbreakable piece
    assert "<span class='num'>[1.38,</span> <span class='num'>1.45]</span>" in html
    assert "python-flint" in html and "0.9.0" in html
    assert "1.5 s" in html
    # each number row carries its own label: the mt3 row is tested, not proved
    assert html.count("badge badge-tested") >= 2  # the mt3 row and the campaign
    assert "at rest" in html or ">rest<" in html
    assert "data:image/png;base64," in html
    assert "<svg" in html and "a &lt; b" in html and "rdf:RDF" not in html


def test_numbers_can_break_only_after_the_comma_of_an_interval() -> None:
    long = F(-883083, 10 ** 9)
    row = NumberRow("pose at mt1", "mt1", "proved", (("Y'", (long, -long)),))
    huge = F(4138576089278385 ** 5, 2361183241434822606848 ** 5)
    html = render_html(page(numbers=[row], params={"slack": huge, "half": F(1, 2)}))
    css = html.split("<style>", 1)[1].split("</style>", 1)[0]
    # break-all (which split "0.00088308" from "3]" at 1,400 px) is left on hashes only
    assert css.count("break-all") == 1 and ".hash{word-break:break-all}" in css
    assert ".num{white-space:nowrap}" in css
    assert ("<span class='num'>[-0.000883083,</span> <span class='num'>0.000883083]</span>"
            in html)
    assert "<span class='num'>1/2</span>" in html
    # an exact rational too long for any column is not inlined (it could only overflow)
    assert str(huge.numerator) not in html.split("<details>", 1)[0].replace(
        f"title='{huge.numerator}/{huge.denominator}'", "")
    assert "characters, in certificate.json" in html
    # every table scrolls in its own box, so a wide one cannot widen the page
    assert html.count("<div class='wide'><table>") == html.count("<table>") > 3


def test_creation_time_is_the_certificates_or_flagged_missing() -> None:
    assert "2026-12-14T00:00:00+00:00" in render_html(page())
    html = render_html(page(created=None))
    assert "not recorded</span> (page rendered" in html


@pytest.mark.parametrize("label", LABELS)
def test_each_label_has_a_distinct_badge(label: str) -> None:
    html = render_html(page(label=label))
    assert f"badge badge-{label} big" in html
    others = [lab for lab in LABELS if lab != label]
    assert not any(f"badge badge-{o} big" in html for o in others)


def test_write_report_is_atomic_and_leaves_no_temp_files(tmp_path: Path) -> None:
    out = tmp_path / "cert"
    path = write_report(out, page())
    assert path == out / "index.html"
    assert sorted(p.name for p in out.iterdir()) == ["certificate.json", "index.html"]
    assert json.loads((out / "certificate.json").read_text())["program"]["name"] == EVIL
    assert "PROVED" in path.read_text(encoding="utf-8")
    assert os.stat(path).st_mode & 0o777 == 0o644
    # rewriting replaces in place, still no leftovers
    write_report(out, page(label="refuted"))
    assert sorted(p.name for p in out.iterdir()) == ["certificate.json", "index.html"]
    assert "REFUTED" in path.read_text(encoding="utf-8")


def test_a_failed_write_keeps_the_old_page_and_removes_the_temp(tmp_path: Path,
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    write_report(tmp_path, page())
    before = (tmp_path / "index.html").read_bytes()

    def boom(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(atomic_mod.os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        write_report(tmp_path, page(label="vacuous"))
    monkeypatch.undo()
    assert (tmp_path / "index.html").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["certificate.json", "index.html"]


def test_cited_paper_numbers_have_their_own_marker_but_cannot_be_a_result() -> None:
    row = NumberRow("paper's box", "mt3", "paper", (("X'", (F(27, 20), F(147, 100))),),
                    frame="target", source="spec §2.5")
    html = render_html(page(numbers=[row], campaigns=[]))
    assert "badge badge-paper" in html and "§ PAPER (cited)" in html
    assert "badge badge-proved\"" not in html.replace("badge badge-proved big", "")
    with pytest.raises(InputError, match="page.label"):
        page(label="paper")


def test_bad_page_input_names_the_field(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="label"):
        page(label="proven")
    with pytest.raises(InputError, match="program_sha256"):
        page(program_sha256="xyz")
    with pytest.raises(InputError, match="exact"):
        NumberRow("box", "rest", "proved", (("x", (0.1, 0.2)),))
    with pytest.raises(InputError, match="certificate"):
        render_html(page(certificate={"x": float("nan")}))
    with pytest.raises(InputError, match="directory"):
        (tmp_path / "f").write_text("x")
        write_report(tmp_path / "f", page())
    with pytest.raises(InputError, match="violations"):
        CampaignSummary(3, "random", violations=4)
    assert CampaignSummary(3, "random", violations=1).label == "refuted"
    assert CampaignSummary(3, "random").label == "tested"


@pytest.mark.parametrize("svg, what", [
    ('<svg xmlns="http://www.w3.org/2000/svg"><script>alert(1)</script></svg>', "script"),
    ('<svg xmlns="http://www.w3.org/2000/svg" onload="alert(1)"/>', "onload"),
    ('<svg xmlns="http://www.w3.org/2000/svg" xmlns:x="http://www.w3.org/1999/xlink">'
     '<a x:href="javascript:alert(1)">k</a></svg>', "javascript"),
    ('<svg xmlns="http://www.w3.org/2000/svg"><foreignObject/></svg>', "foreignObject"),
    ("<html/>", "root"),
    ("<svg", "well-formed"),
])
def test_svg_pictures_are_sanitised(svg: str, what: str) -> None:
    with pytest.raises(InputError, match=what):
        render_html(page(pictures=[Picture("d", svg, "svg")]))


def test_inline_svg_keeps_its_structure() -> None:
    html = render_html(page(pictures=[Picture("d", TINY_SVG, "svg")]))
    start = html.index("<svg")
    inline = html[start:html.index("</svg>", start) + 6]
    root = ET.fromstring(inline)
    assert [el.tag.split("}")[1] for el in root.iter()] == ["svg", "rect", "text"]
