"""The certificate page as a browser shows it: headless Chromium (Debian's ``chromium``) renders
the page that ``roscert certify icreate --target 1,1 --report DIR`` and ``roscert demo`` write,
takes screenshots and measures the layout at 1,000 and 1,400 px: no horizontal overflow, no table
or figure that needs its own scrollbar, no number split across two lines.

The page has no scripts (by design); :func:`measure` renders a copy of it with one measuring script
appended, which writes its findings as JSON into the DOM that ``--dump-dom`` prints. Standard
library only (Pillow, matplotlib's own dependency, to look inside the screenshots). Without
``chromium`` the tests fail in CI (``CI=true``) and skip elsewhere. ``ROSCERT_SCREENSHOTS=DIR``
keeps the screenshots for people to look at.
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import pytest

TIMEOUT = 180  # s per browser run: generous, CI machines are loaded

# Runs in the page after load. "broken" lists every number token (digits with an optional sign,
# decimal point, exponent or "/denominator") whose text lies on more than one line box: a Range
# over a token that wraps has one client rect per line. "scrollers" lists boxes that need their
# own horizontal scrollbar (a table or figure wider than the page's column).
_MEASURE_JS = r"""
<script>
window.addEventListener("load", () => {
  const de = document.documentElement;
  const number = /(?<![\w.\/-])-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?:\/\d+)?(?![\w])/g;
  const broken = [];
  let tokens = 0;
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    const el = n.parentElement;
    if (!el || el.closest("svg, pre, .hash, script, details:not([open])")) continue;
    if (!el.getClientRects().length) continue;
    for (const m of n.data.matchAll(number)) {
      tokens++;
      const r = document.createRange();
      r.setStart(n, m.index);
      r.setEnd(n, m.index + m[0].length);
      // zero-width rects mark a line break just before or after the token, not inside it
      const lines = new Set(Array.from(r.getClientRects()).filter(q => q.width > 0.5)
                                .map(q => Math.round(q.top)));
      if (lines.size > 1) broken.push(m[0] + " in: " + n.data.slice(0, 60));
    }
  }
  const scrollers = [];
  for (const el of document.querySelectorAll(".wide, figure")) {
    if (el.getClientRects().length && el.scrollWidth > el.clientWidth + 1)
      scrollers.push(el.tagName + "." + el.className + " " + el.scrollWidth + ">" + el.clientWidth);
  }
  const out = document.createElement("pre");
  out.id = "roscert-measure";
  out.textContent = JSON.stringify({
    innerWidth: window.innerWidth, clientWidth: de.clientWidth, scrollWidth: de.scrollWidth,
    bodyScrollWidth: document.body.scrollWidth, tokens: tokens, broken: broken,
    scrollers: scrollers, images: document.images.length,
    imagesLoaded: Array.from(document.images).filter(i => i.complete && i.naturalWidth > 0).length,
  });
  document.body.appendChild(out);
});
</script>
"""


def chromium() -> str:
    """The Chromium executable; a missing browser fails the test in CI and skips it elsewhere."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        msg = "chromium is not installed (Debian package: chromium)"
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail(msg + "; CI must install it")
        pytest.skip(msg)
    return exe


def _run(args: list[str], width: int, height: int) -> subprocess.CompletedProcess[str]:
    with tempfile.TemporaryDirectory(prefix="roscert-chromium-") as profile:
        # a fresh profile, no network, no background services: the page is a local file
        cmd = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
               "--no-first-run", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--disable-extensions",
               "--mute-audio", "--force-device-scale-factor=1", f"--user-data-dir={profile}", f"--window-size={width},{height}",
               *args]
        env = dict(os.environ, HOME=profile)  # crash reports and caches stay in the profile
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT, env=env,
                             check=False)
    if res.returncode != 0:
        raise AssertionError(f"chromium exited {res.returncode}: {res.stderr[-2000:]}")
    if "Page load failed" in res.stderr:  # headless chromium still exits 0 then
        raise AssertionError("chromium could not load the page: " + res.stderr[-500:])
    return res


def screenshot(page: Path, out: Path, width: int, height: int) -> tuple[int, int]:
    """A ``width × height`` screenshot of ``page`` written to ``out``; its pixel size."""
    _run([f"--screenshot={out}", page.resolve().as_uri()], width, height)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "the screenshot is not a PNG"
    w, h = struct.unpack(">II", data[16:24])  # IHDR: width, height
    return w, h


def measure(page: Path, width: int, height: int = 900) -> dict[str, Any]:
    """Layout facts of ``page`` at a window ``width`` px wide, measured by Chromium (see the
    script above)."""
    text = page.read_text(encoding="utf-8")
    assert "</body>" in text
    probe = page.with_name(f".measure-{width}-{page.name}")
    probe.write_text(text.replace("</body>", _MEASURE_JS + "</body>", 1), encoding="utf-8")
    try:
        res = _run(["--dump-dom", probe.resolve().as_uri()], width, height)
    finally:
        probe.unlink()
    m = re.search(r'<pre id="roscert-measure">(.*?)</pre>', res.stdout, re.S)
    assert m is not None, f"the measuring script did not run: {res.stdout[-500:]}"
    return json.loads(html.unescape(m.group(1)))  # type: ignore[no-any-return]


WIDTHS = (1000, 1400)


def _roscert(*args: str) -> None:
    res = subprocess.run([sys.executable, "-m", "roscert", *args], capture_output=True,
                         text=True, timeout=600, check=False)
    assert res.returncode == 0, res.stdout[-1500:] + res.stderr[-1500:]


@pytest.fixture(scope="module")
def pages(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The pages users get from the two commands that write one."""
    chromium()  # fail or skip before the minutes of work below
    root = tmp_path_factory.mktemp("pages")
    _roscert("certify", "icreate", "--target", "1,1", "--report", str(root / "certify"))
    _roscert("demo", "--runs", "5000", "--out", str(root / "demo"))
    return {"certify": root / "certify" / "index.html", "demo": root / "demo" / "index.html"}


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("name", ["certify", "demo"])
def test_no_horizontal_overflow_and_no_split_number(pages: dict[str, Path], name: str,
                                                    width: int) -> None:
    m = measure(pages[name], width)
    assert m["innerWidth"] == width, m
    # the page is exactly as wide as the window's content area: nothing to scroll sideways
    assert m["scrollWidth"] <= m["clientWidth"], m
    assert m["bodyScrollWidth"] <= m["clientWidth"], m
    # no table or figure needs a scrollbar of its own at this width either
    assert m["scrollers"] == [], m
    # the numbers were looked at (boxes, parameters, campaigns, tables) and none is split
    assert m["tokens"] > 150, m
    assert m["broken"] == [], m
    assert m["images"] >= 1 and m["imagesLoaded"] == m["images"], m


@pytest.mark.parametrize("width", WIDTHS)
def test_screenshot(pages: dict[str, Path], width: int, tmp_path: Path) -> None:
    from PIL import Image

    keep = os.environ.get("ROSCERT_SCREENSHOTS")
    out_dir = Path(keep) if keep else tmp_path
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / f"certify-{width}.png"
    assert screenshot(pages["certify"], out, width, 2400) == (width, 2400)
    img = Image.open(out).convert("RGB")
    colours = {c for _n, c in img.getcolors(1 << 24) or []}
    # the page was painted, not a blank or an error page: the proved badge's green, and the
    # plot's rest-box green and target red somewhere in the first 2,400 px
    assert len(colours) > 200
    assert (0x1B, 0x5E, 0x20) in colours  # .badge-proved background
    # nothing is painted beyond the page's column (max-width 1180 px + 24 px padding)
    column = min(width - 15, 1180 + 48)
    margin = (width - 15 - column) // 2
    if margin > 4:
        right = img.crop((width - 15 - margin + 2, 0, width - 15, 2400))
        assert len({c for _n, c in right.getcolors(1 << 24) or []}) == 1  # page background only


def test_the_measurement_sees_overflow_and_split_numbers(tmp_path: Path) -> None:
    """The checks above can fail: the old CSS (break-all) and a too-wide box are caught."""
    page = tmp_path / "bad.html"
    page.write_text("<!DOCTYPE html><html><body><p style='width:90px;font-family:monospace;"
                    "word-break:break-all'>[-0.000883083, 0.000883083]</p>"
                    "<div class='wide' style='overflow-x:auto'><div style='width:1500px'>x</div>"
                    "</div><div style='width:1200px'>wide</div></body></html>", encoding="utf-8")
    m = measure(page, 1000)
    assert m["scrollWidth"] > m["clientWidth"]
    assert any(b.startswith("-0.000883083") or b.startswith("0.000883083") for b in m["broken"])
    assert len(m["scrollers"]) == 1
