"""The certificate page: one self-contained ``index.html`` (PNG as data URIs, SVG inline, no
scripts, no external resources), written atomically, plus ``certificate.json`` when given.

Every user-controlled string is HTML-escaped; SVG is re-serialised from its parse tree through an
allow-list (SVG elements, plain and ``xlink`` attributes, no scripts or event handlers), so a
picture cannot smuggle markup into the page either.
"""

from __future__ import annotations

import base64
import dataclasses
import datetime as _dt
import json
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from fractions import Fraction
from pathlib import Path
from typing import Any

from roscert._io import atomic_write_bytes, output_dir
from roscert.errors import InputError
from roscert.report._format import esc, fmt_exact, fmt_interval, fmt_number, fmt_value, to_exact
from roscert.report._model import CampaignSummary, NumberRow, PageData, Picture, Table

LABEL_MEANING: dict[str, str] = {
    "proved": "established for all behaviours allowed by the stated specs (exact rationals, "
              "validated arb balls, or an SMT unsat)",
    "checked": "one concrete run (simulated, live or recorded) satisfied the specs and the property",
    "tested": "a campaign of sampled or adversarial runs found no violation",
    "refuted": "a run that satisfies the specs and breaks the property was found",
    "vacuous": "the assumptions admit no execution, so the claim holds trivially and says nothing",
    "unknown": "nothing was established either way (a solver answered unknown or a budget ran "
               "out); this page claims nothing",
    "paper": "cited, not a roscert claim: the paper's closed-form bound (spec §2.5, proved in Coq "
             "at mt3 under its hypotheses), evaluated by roscert with outward rounding",
}
_BADGE_TEXT = {"proved": "✔ PROVED", "checked": "✓ CHECKED", "tested": "≈ TESTED",
               "refuted": "✗ REFUTED", "vacuous": "∅ VACUOUS", "paper": "§ PAPER (cited)",
               "unknown": "? UNKNOWN"}

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"DejaVu Sans",sans-serif;margin:0;
 color:#212121;background:#fafafa;line-height:1.45}
main{max-width:1180px;margin:0 auto;padding:24px}
h1{font-size:1.6em;margin:0 0 8px}h2{font-size:1.2em;margin:28px 0 8px;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:6px 0;background:white}
th,td{border:1px solid #d0d0d0;padding:4px 8px;text-align:left;vertical-align:top}
th{background:#f0f0f0}code,.mono{font-family:"DejaVu Sans Mono",Menlo,Consolas,monospace;
 font-size:.92em}
.num{white-space:nowrap}
.hash{word-break:break-all}
.wide{max-width:100%;overflow-x:auto}
.badge{display:inline-block;font-weight:700;letter-spacing:.04em;border-radius:4px;
 padding:2px 9px;font-size:.85em;white-space:nowrap}
.badge-proved{background:#1b5e20;color:#fff;border:2px solid #1b5e20}
.badge-checked{background:#0d47a1;color:#fff;border:2px solid #0d47a1}
.badge-tested{background:#fff8e1;color:#e65100;border:2px dashed #e65100}
.badge-refuted{background:#b71c1c;color:#fff;border:2px solid #b71c1c}
.badge-vacuous{background:repeating-linear-gradient(45deg,#eee,#eee 4px,#ccc 4px,#ccc 8px);
 color:#424242;border:2px dotted #616161}
.badge-unknown{background:#fff;color:#212121;border:2px dashed #212121}
.badge-paper{background:#fff;color:#455a64;border:2px double #78909c;font-weight:600}
.big{font-size:1.15em;padding:4px 14px}
.meaning{color:#555;margin:4px 0 0}
.notes{background:#fff3e0;border-left:4px solid #ef6c00;padding:6px 12px}
figure{margin:14px 0;background:white;border:1px solid #ddd;padding:8px;overflow-x:auto}
figcaption{color:#444;font-size:.92em;margin-top:4px}
img,figure>svg{max-width:100%;height:auto}
pre{background:#f5f5f5;border:1px solid #ddd;padding:8px;overflow-x:auto;font-size:.85em}
.exact{color:#777;font-size:.85em}
.missing{color:#b71c1c}
h3{font-size:1.02em;margin:16px 0 4px}
"""


def badge(label: str, big: bool = False) -> str:
    """The HTML badge of a claim label (distinct colour, border style, symbol and text)."""
    cls = f"badge badge-{label}" + (" big" if big else "")
    return f'<span class="{cls}" title="{esc(LABEL_MEANING[label])}">{_BADGE_TEXT[label]}</span>'


def _param_items(params: Any) -> list[tuple[str, Any]]:
    if dataclasses.is_dataclass(params) and not isinstance(params, type):
        return [(f.name, getattr(params, f.name)) for f in dataclasses.fields(params)]
    if isinstance(params, Mapping):
        return [(str(k), v) for k, v in params.items()]
    raise InputError(f"params must be a mapping or a dataclass, got {type(params).__name__}",
                     field="params", allowed="mapping name -> value, or a dataclass")


_EXACT_INLINE = 60
"""Longest exact rational (characters) shown inline; a longer one would force its column wider
than the page (numbers never wrap), so it is in the tooltip and certificate.json instead."""


def _num(text: str) -> str:
    """One number (or one end of an interval) that the browser may not break across lines."""
    return f"<span class='num'>{esc(text)}</span>"


def _value_cell(value: Any) -> str:
    if isinstance(value, (int, Fraction)) and not isinstance(value, bool):
        q = Fraction(value)
        exact = fmt_exact(q)
        shown = fmt_number(q)
        if shown != exact:
            if len(exact) > _EXACT_INLINE:
                return (f"<span title='{esc(exact)}'>{_num(shown)} <span class='exact'>(exact: "
                        f"{len(exact)} characters, in certificate.json)</span></span>")
            return f"{_num(shown)} <span class='exact mono'>= {_num(exact)}</span>"
        if q.denominator != 1:
            return f"{_num(exact)} <span class='exact'>≈ {_num(f'{float(q):.6g}')}</span>"
        return _num(exact)
    return f"<span class='mono'>{esc(fmt_value(value, 300))}</span>"


def _interval_cell(lo: Any, hi: Any) -> str:
    """``[lo, hi]`` whose only line-break opportunity is the space after the comma."""
    shown = fmt_interval(lo, hi)
    left, right = shown.split(", ", 1)  # fmt_interval's ends never contain ", "
    body = f"{_num(left + ',')} {_num(right)}"
    qlo, qhi = to_exact(lo, "lo"), to_exact(hi, "hi")
    if qlo is not None and qhi is not None:
        exact = f"[{fmt_exact(qlo)}, {fmt_exact(qhi)}]"
        tip = exact if len(exact) <= 400 else "exact ends in certificate.json"
        return f'<span class="mono" title="{esc(tip)}">{body}</span>'
    return f'<span class="mono">{body}</span>'


def _numbers_table(rows: tuple[NumberRow, ...]) -> str:
    out = ["<table><tr><th>claim</th><th>label</th><th>instant</th><th>frame</th>"
           "<th>box</th><th>source</th></tr>"]
    for row in rows:
        # one coordinate a line, kept whole: the table is narrow enough for 1,000 px windows,
        # and a narrower window scrolls the table rather than splitting an interval
        coords = "<br>".join(f"<span class='num'><b>{esc(k)}</b> ∈ "
                             f"{_interval_cell(iv.lo, iv.hi)}</span>" for k, iv in row.coords)
        when = esc(row.instant)
        if row.time is not None:
            when += (f"<br><span class='exact num'>t ∈ "
                     f"{_interval_cell(row.time.lo, row.time.hi)} s</span>")
        out.append(f"<tr><td>{esc(row.name)}</td><td>{badge(row.label)}</td>"
                   f"<td>{when}</td><td>{esc(row.frame)}</td><td>{coords}</td>"
                   f"<td>{esc(row.source)}</td></tr>")
    out.append("</table><p class='meaning'>Exact ends are rounded outward for display (lower "
               "ends down, upper ends up); hover for the exact rationals.</p>")
    return "\n".join(out)


def _campaign_table(c: CampaignSummary) -> str:
    head = (f"<p>{badge(c.label)} <b>{c.runs}</b> run{'s' if c.runs != 1 else ''}, plant "
            f"<b>{esc(c.plant)}</b>, {c.violations} violation{'s' if c.violations != 1 else ''}"
            + (f", seed {c.seed}" if c.seed is not None else "")
            + (f", {c.seconds:.3g} s" if c.seconds is not None else "") + "</p>")
    if not c.spreads:
        return head
    out = [head, f"<table><tr><th>coordinate</th><th>observed spread {badge(c.label)}</th>"
                 "<th>compared with</th><th>tightness (compared width / observed width)</th></tr>"]
    for s in c.spreads:
        proved = (f"{_interval_cell(s.proved.lo, s.proved.hi)} {badge(s.proved_label)}"
                  if s.proved is not None else "—")
        tight = esc(fmt_number(s.tightness, 4)) if s.tightness is not None else "—"
        out.append(f"<tr><td>{esc(s.coordinate)}</td>"
                   f"<td>{_interval_cell(s.observed.lo, s.observed.hi)}</td><td>{proved}</td>"
                   f"<td>{tight}</td></tr>")
    out.append("</table>")
    return "\n".join(out)


_SVG_NS = "http://www.w3.org/2000/svg"
_XLINK_NS = "http://www.w3.org/1999/xlink"
_FORBIDDEN = {"script", "foreignobject", "iframe", "object", "embed", "handler", "listener"}


def _local(tag: str, ns_ok: tuple[str, ...], what: str) -> tuple[str, str]:
    if tag.startswith("{"):
        ns, name = tag[1:].split("}", 1)
        if ns not in ns_ok:
            raise InputError(f"svg {what} {tag!r} is outside the SVG namespaces",
                             field="picture.data", allowed="SVG and xlink names only")
        return ns, name
    return "", tag


def _svg_inline(svg: str) -> str:
    """``svg`` re-serialised for inline use through an allow-list (see module doc)."""
    try:
        root = ET.fromstring(svg)
    except ET.ParseError as exc:
        raise InputError(f"svg picture is not well-formed XML: {exc}", field="picture.data",
                         allowed="an SVG document") from exc
    ns, name = _local(root.tag, (_SVG_NS,), "element")
    if name != "svg":
        raise InputError(f"svg picture's root is {name!r}", field="picture.data",
                         allowed="an <svg> root element")
    parts: list[str] = []

    def walk(el: ET.Element, top: bool) -> None:
        if el.tag == f"{{{_SVG_NS}}}metadata":
            return  # RDF metadata (e.g. matplotlib's) is in foreign namespaces and not shown
        _ns, tag = _local(el.tag, (_SVG_NS,), "element")
        if tag.lower() in _FORBIDDEN:
            raise InputError(f"svg picture contains <{tag}>", field="picture.data",
                             allowed="static SVG without scripts or embedded documents")
        attrs = []
        if top:
            attrs.append(f'xmlns="{_SVG_NS}"')
        for key, value in el.attrib.items():
            ans, aname = _local(key, (_XLINK_NS,), "attribute")
            if aname.lower().startswith("on"):
                raise InputError(f"svg picture has an event handler attribute {aname!r}",
                                 field="picture.data", allowed="no on* attributes")
            if aname == "href" and not (value.startswith("#") or value.startswith("data:image/")):
                raise InputError(f"svg picture links to {value[:40]!r}", field="picture.data",
                                 allowed="internal (#id) or data:image/ links only")
            attrs.append(f'{"xlink:" if ans else ""}{aname}="{esc(value)}"')
        if top and any(k.startswith("{" + _XLINK_NS) for e in el.iter() for k in e.attrib):
            attrs.append(f'xmlns:xlink="{_XLINK_NS}"')
        parts.append(f"<{tag}{' ' if attrs else ''}{' '.join(attrs)}>")
        if el.text:
            parts.append(esc(el.text))
        for child in el:
            walk(child, False)
            if child.tail:
                parts.append(esc(child.tail))
        parts.append(f"</{tag}>")

    walk(root, True)
    return "".join(parts)


def _picture(p: Picture) -> str:
    if p.kind == "png":
        assert isinstance(p.data, bytes)
        src = "data:image/png;base64," + base64.b64encode(p.data).decode("ascii")
        body = f'<img src="{src}" alt="{esc(p.caption)}">'
    else:
        assert isinstance(p.data, str)
        body = _svg_inline(p.data)
    return f"<figure>{body}<figcaption>{esc(p.caption)}</figcaption></figure>"


def _certificate_text(cert: Mapping[str, Any]) -> str:
    try:
        return json.dumps(cert, indent=2, ensure_ascii=False, allow_nan=False) + "\n"
    except (TypeError, ValueError) as exc:
        raise InputError(f"certificate is not JSON-serialisable: {exc}", field="certificate",
                         allowed="JSON values (exact numbers as 'p/q' strings)") from exc


def _sha_row(name: str, sha: str | None) -> str:
    if sha is None:
        return (f"<tr><th>{esc(name)}</th><td><b class='missing'>not recorded</b> — this "
                "certificate cannot be matched to a program; a changed program would go "
                "unnoticed</td></tr>")
    # a hash is an identifier, not a number: it may break anywhere on a narrow screen
    return f"<tr><th>{esc(name)}</th><td class='mono hash'>{esc(sha)}</td></tr>"


def _table(t: Table) -> str:
    out = [f"<h3>{esc(t.title)}</h3><table><tr>"
           + "".join(f"<th>{esc(h)}</th>" for h in t.header) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{_value_cell(c)}</td>" for c in row) + "</tr>"
            for row in t.rows]
    out.append("</table>")
    return "\n".join(out)


def render_html(page: PageData) -> str:
    """The page as one HTML document (``str``); see :func:`write_report`."""
    rendered = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    # the certificate's own time if it records one; the render time is never passed off as it
    created = (esc(page.created) if page.created
               else f"<span class='missing'>not recorded</span> (page rendered {esc(rendered)})")
    seconds = f"{float(page.seconds):.3g} s" if page.seconds is not None else "—"
    h: list[str] = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{esc(page.title)} — {esc(page.label)}</title>",
        f"<style>{_CSS}</style></head><body><main>",
        f"<h1>{esc(page.title)}</h1>",
        f"<p>{badge(page.label, big=True)}</p>",
        f"<p class='meaning'><b>{esc(page.label)}</b>: {esc(LABEL_MEANING[page.label])}.</p>",
        "<h2>Property</h2>",
        f"<p>{esc(page.property)}</p>",
        "<h2>Program</h2><table>",
        f"<tr><th>name</th><td>{esc(page.program_name)}</td></tr>",
        _sha_row("program sha256", page.program_sha256),
        *([_sha_row("parameters sha256", page.params_sha256)] if page.params_sha256 else []),
        f"<tr><th>created</th><td>{created}</td></tr>",
        f"<tr><th>time taken</th><td>{esc(seconds)}</td></tr>",
        "</table>",
    ]
    if page.notes:
        h.append("<h2>Notes</h2><div class='notes'><ul>")
        h += [f"<li>{esc(n)}</li>" for n in page.notes]
        h.append("</ul></div>")
    h.append("<h2>Numbers</h2>")
    h.append(_numbers_table(tuple(page.numbers)) if page.numbers else "<p>none</p>")
    items = _param_items(page.params)
    h.append("<h2>Parameters</h2>")
    if items:
        h.append("<table><tr><th>parameter</th><th>value</th></tr>")
        h += [f"<tr><td class='mono'>{esc(k)}</td><td>{_value_cell(v)}</td></tr>"
              for k, v in items]
        h.append("</table>")
    else:
        h.append("<p>none</p>")
    h.append("<h2>Assumptions</h2>")
    if page.assumptions:
        h.append("<ul>" + "".join(f"<li>{esc(a)}</li>" for a in page.assumptions) + "</ul>")
    else:
        h.append("<p>none stated</p>")
    if page.tables:
        h.append("<h2>Details</h2>")
        h += [_table(t) for t in page.tables]
    if page.campaigns:
        h.append("<h2>Campaigns</h2>")
        h += [_campaign_table(c) for c in page.campaigns]
    if page.pictures:
        h.append("<h2>Figures</h2>")
        h += [_picture(p) for p in page.pictures]
    h.append("<h2>Solvers and libraries</h2>")
    if page.versions:
        h.append("<table><tr><th>name</th><th>version</th></tr>")
        h += [f"<tr><td>{esc(k)}</td><td class='mono'>{esc(v)}</td></tr>"
              for k, v in page.versions.items()]
        h.append("</table>")
    else:
        h.append("<p>none recorded</p>")
    if page.certificate is not None:
        h.append("<h2>Certificate (certificate.json)</h2><details><summary>show JSON</summary>"
                 f"<pre>{esc(_certificate_text(page.certificate))}</pre></details>")
    h.append("</main></body></html>")
    # every table gets its own horizontal scroller: a table wider than the window (numbers never
    # wrap) scrolls in place instead of widening the page; user text is escaped, so "<table"
    # only ever comes from this module
    return ("\n".join(h) + "\n").replace("<table>", "<div class='wide'><table>").replace(
        "</table>", "</table></div>")


def write_report(directory: str | os.PathLike[str], page_data: PageData) -> Path:
    """Write the certificate page to ``directory/index.html`` (created if missing) and, when
    ``page_data.certificate`` is set, the JSON to ``directory/certificate.json``; returns the
    path of ``index.html``. Each file is written atomically (temporary file in the same
    directory, ``fsync``, ``os.replace``), so a reader never sees a partial page."""
    if not isinstance(page_data, PageData):
        raise InputError(f"page_data must be a PageData, got {type(page_data).__name__}",
                         field="page_data", allowed="roscert.report.PageData")
    html_text = render_html(page_data)  # render fully before touching the disk
    out = output_dir(directory, "directory")
    if page_data.certificate is not None:
        atomic_write_bytes(out / "certificate.json",
                           _certificate_text(page_data.certificate).encode("utf-8"))
    return atomic_write_bytes(out / "index.html", html_text.encode("utf-8"))
