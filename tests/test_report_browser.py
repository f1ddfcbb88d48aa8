"""report.html in a real browser (headless Chromium): every image decodes, nothing outside
the file is requested, the summary and the target lines are there, and the page fits 600 px.

A probe script appended to a copy of the page records, after the load event, each image's
naturalWidth, every URL the page references (src, href, srcset, CSS url()) and every resource
the browser fetched, into the DOM that ``--dump-dom`` prints. A negative control injects a
broken image, an external image and a file beside the page into another copy, and checks that
the probe reports them. Skipped when Chromium is not installed (``.ci/run`` installs it).
"""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from robust_ascent.report.paper_figures import written_figures
from test_report_content import QuickReport, quick_reproduction

CHROMIUM = shutil.which("chromium") or (
    "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="headless Chromium is not installed (Debian: apt-get install -y "
    "--no-install-recommends chromium; .ci/run does it)")

PROBE = """
<script>
window.addEventListener("load", () => {
  const referenced = [];
  for (const el of document.querySelectorAll("[src],[href],[srcset],[poster],[data]")) {
    for (const attr of ["src", "href", "srcset", "poster", "data"]) {
      const value = el.getAttribute(attr);
      if (value === null) continue;
      referenced.push(attr === "src" || attr === "href" ? el[attr] || value : value);
    }
  }
  for (const sheet of document.styleSheets) {
    for (const rule of sheet.cssRules) {
      for (const m of rule.cssText.matchAll(/url\\(["']?([^"')]+)/g)) referenced.push(m[1]);
    }
  }
  const result = {
    images: [...document.images].map(img => ({
      src: img.src.slice(0, 40), alt: img.alt, width: img.naturalWidth,
      complete: img.complete})),
    referenced: referenced.filter(u => !u.startsWith("data:")),
    fetched: performance.getEntriesByType("resource").map(e => e.name)
      .filter(u => !u.startsWith("data:")),
    headings: [...document.querySelectorAll("h1,h2")].map(h => h.textContent),
    captions: [...document.querySelectorAll("figcaption")].map(c => c.textContent),
    summary: (() => {
      const h = [...document.querySelectorAll("h2")].find(e => e.textContent === "Summary");
      return h && h.nextElementSibling ? h.nextElementSibling.textContent : "";
    })(),
    title: document.title,
    pageWidth: document.documentElement.scrollWidth,
    viewportWidth: window.innerWidth,
    layout: (() => {
      const style = getComputedStyle(document.body);
      const content = document.body.clientWidth - parseFloat(style.paddingLeft)
        - parseFloat(style.paddingRight);
      const rect = el => { const r = el.getBoundingClientRect();
        return {x: r.x, y: r.y + window.scrollY, width: r.width, height: r.height}; };
      const h = [...document.querySelectorAll("h2")].find(e => e.textContent === "Summary");
      return {
        contentWidth: content,
        tables: [...document.querySelectorAll("table")].map(t => ({
          width: t.getBoundingClientRect().width,
          boxWidth: t.parentElement.clientWidth, boxScroll: t.parentElement.scrollWidth,
          cellFontPx: Math.min(...[...t.querySelectorAll("td,th")].map(
            c => parseFloat(getComputedStyle(c).fontSize))),
          head: t.querySelector("th") ? t.querySelector("th").textContent : ""})),
        figures: [...document.querySelectorAll("figure img")].map(i => ({
          alt: i.alt.slice(0, 40), width: i.getBoundingClientRect().width,
          natural: i.naturalWidth})),
        viewport: (document.querySelector("meta[name=viewport]") || {}).content || "",
        summary: h && h.nextElementSibling ? rect(h.nextElementSibling) : null,
        summaryItems: h && h.nextElementSibling ? h.nextElementSibling.children.length : 0,
      };
    })(),
  };
  const out = document.createElement("pre");
  out.id = "probe-result";
  out.textContent = JSON.stringify(result);
  document.body.appendChild(out);
});
</script>
"""


def _chromium(url: str, width: int, *extra: str) -> subprocess.CompletedProcess[str]:
    """Headless Chromium on ``url`` at ``width`` x WINDOW_HEIGHT px, nothing from the
    network."""
    assert CHROMIUM is not None
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={profile}", f"--window-size={width},"
             f"{WINDOW_HEIGHT}", "--hide-scrollbars", "--host-resolver-rules=MAP * ~NOTFOUND",
             "--virtual-time-budget=5000", *extra, url],
            capture_output=True, text=True, timeout=120)


WINDOW_HEIGHT = 2400
"""px: tall enough that the screenshot holds the title and the whole summary."""


def _probe(page: Path, inject: str = "", width: int = 600) -> dict[str, Any]:
    """Open ``page`` with the probe (and ``inject``) appended, in headless Chromium at
    ``width`` px wide; the probe's findings."""
    text = page.read_text()
    probed = page.with_name(f"probe-{page.name}")
    probed.write_text(text.replace("</body>", inject + PROBE + "</body>"))
    done = _chromium(probed.as_uri(), width, "--dump-dom")
    found = re.search(r'<pre id="probe-result">(.*?)</pre>', done.stdout, flags=re.S)
    assert found is not None, f"no probe result; chromium said: {done.stderr[-2000:]}"
    return json.loads(html.unescape(found.group(1)))


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> QuickReport:
    return quick_reproduction(tmp_path_factory)


@pytest.fixture(scope="module")
def probed(report: QuickReport) -> dict[str, Any]:
    return _probe(report.folder / "report.html")


@pytest.fixture(scope="module")
def probed_wide(report: QuickReport) -> dict[str, Any]:
    return _probe(report.folder / "report.html", width=1280)


def test_every_image_decodes(probed, report):
    images = probed["images"]
    assert len(images) == len(written_figures(report.rep))
    broken = [img["alt"][:60] for img in images if not img["complete"] or img["width"] <= 0]
    assert broken == []
    assert all(img["src"].startswith("data:image/png;base64,") for img in images)


def test_nothing_outside_the_file_is_requested(probed):
    assert probed["referenced"] == []
    assert probed["fetched"] == []


def test_summary_and_target_lines_are_shown(probed, report):
    assert probed["headings"][1] == "Summary"
    assert "Feasible designs" in probed["summary"]
    assert "quick run: not the paper's settings" in probed["title"]
    captions = {c.split(":")[0]: c for c in probed["captions"]}
    repeated = ("Figure 8", "Figure 9")  # not drawn where the optima coincide
    assert all((figure in captions) is not report.rep.optima_coincide for figure in repeated)
    for figure in ("Figure 6", "Figure 7", "Figure 11", "Figure 12", "Figure 15",
                   *([] if report.rep.optima_coincide else repeated)):
        assert "the target, " in captions[figure], figure
    assert "the target, 200 km" in captions["Figure 6"]
    assert "the target, 7800 m/s" in captions["Figure 12"]
    assert "the target, γ = 0 deg" in captions["Figure 15"]
    assert all("target" in img["alt"] for img in probed["images"]
               if img["alt"].startswith(("Figure 6", "Figure 7", "Figure 11", "Figure 12")))


def test_page_fits_600_px(probed):
    assert probed["viewportWidth"] == 600
    assert probed["pageWidth"] <= probed["viewportWidth"]


def test_the_probe_catches_broken_images_and_outside_requests(report):
    """Negative control: a broken data image, an image from the network and a file beside the
    page must all be reported."""
    beside = "fig06_altitude_dispersion_deterministic.png"  # exists next to the page
    inject = ('<img alt="broken" src="data:image/png;base64,AAAA">'
              '<img alt="external" src="http://example.invalid/x.png">'
              f'<img alt="beside" src="{beside}">')
    found = _probe(report.folder / "report.html", inject)
    widths = {img["alt"]: img["width"] for img in found["images"]}
    assert widths["broken"] == 0 and widths["external"] == 0
    assert len(found["images"]) == len(written_figures(report.rep)) + 3
    assert "http://example.invalid/x.png" in found["referenced"]
    assert any(u.startswith("file://") and u.endswith(beside) for u in found["referenced"])
    assert "http://example.invalid/x.png" in found["fetched"]


# issue 16, must show 1: layout measured in the browser

LAYOUT_SLACK_PX = 1.0
"""Layout widths are fractional; a box is 'wider than the page' beyond this."""
MIN_TABLE_FONT_PX = 12.0
"""Smallest legible table text (px) at a 600 px viewport (the page's is .85em of 16 px)."""


def _too_wide(layout: dict[str, Any]) -> list[str]:
    """Tables and figures wider than the page's content box, or scrolling in their box."""
    page = layout["contentWidth"] + LAYOUT_SLACK_PX
    wide = [f"table '{t['head']}' {t['width']:.0f} px" for t in layout["tables"]
            if t["width"] > page or t["boxScroll"] > t["boxWidth"] + LAYOUT_SLACK_PX]
    wide += [f"figure '{f['alt']}' {f['width']:.0f} px" for f in layout["figures"]
             if f["width"] > page]
    return wide


def test_viewport_meta_is_present(probed):
    assert probed["layout"]["viewport"] == "width=device-width, initial-scale=1"


def test_no_table_or_figure_is_wider_than_the_page_at_1280_px(probed_wide):
    layout = probed_wide["layout"]
    assert probed_wide["viewportWidth"] == 1280
    assert len(layout["tables"]) >= 4 and len(layout["figures"]) >= 10
    assert _too_wide(layout) == []
    assert probed_wide["pageWidth"] <= 1280


def test_the_width_probe_catches_a_table_wider_than_the_page(report):
    """Negative control: a table of one unbreakable long row must be reported."""
    inject = ("<div class='table-scroll'><table><tr><th>wide</th><td>" + "9" * 400
              + "</td></tr></table></div>")
    layout = _probe(report.folder / "report.html", inject, width=1280)["layout"]
    assert [w for w in _too_wide(layout) if w.startswith("table 'wide'")]


def test_tables_and_figures_are_legible_at_600_px(probed):
    layout = probed["layout"]
    assert probed["viewportWidth"] == 600
    assert min(t["cellFontPx"] for t in layout["tables"]) >= MIN_TABLE_FONT_PX
    content = layout["contentWidth"]
    for figure in layout["figures"]:
        # scaled down to the page's width, whole (not cropped, not left at its natural size)
        assert figure["natural"] > content, figure
        assert abs(figure["width"] - content) <= LAYOUT_SLACK_PX, figure


def _ink(image: Any) -> tuple[float, int]:
    """(fraction of dark pixels, rows of text) of a greyscale PIL image: text lines are runs
    of pixel rows holding dark pixels."""

    pixels = np.asarray(image.convert("L"), dtype=float)
    dark = pixels < 128
    rows = dark.any(axis=1)
    lines = int(np.count_nonzero(rows[1:] & ~rows[:-1]) + (1 if rows[:1].any() else 0))
    return float(dark.mean()), lines


def _screenshot(url: str, path: Path) -> Any:
    PIL = pytest.importorskip("PIL.Image")
    done = _chromium(url, 1280, f"--screenshot={path}")
    assert path.is_file(), done.stderr[-2000:]
    return PIL.open(path)


def test_summary_region_renders_with_its_text(report, probed_wide, tmp_path):
    """A screenshot at 1280 px: the page is not blank, and the summary region (where the
    probe found it in the same window) holds text, at least a line per item. No golden
    image: fonts differ between machines."""
    shot = _screenshot((report.folder / "report.html").as_uri(), tmp_path / "page.png")
    assert shot.size == (1280, WINDOW_HEIGHT)
    box = probed_wide["layout"]["summary"]
    assert box is not None and box["y"] + box["height"] <= WINDOW_HEIGHT, box
    assert box["width"] >= 0.9 * probed_wide["layout"]["contentWidth"]
    page_ink, _ = _ink(shot)
    assert page_ink > 0.005
    region = shot.crop((int(box["x"]), int(box["y"]), int(box["x"] + box["width"]),
                        int(box["y"] + box["height"])))
    ink, lines = _ink(region)
    assert 0.01 < ink < 0.4  # text on white: neither blank nor a filled block
    assert lines >= probed_wide["layout"]["summaryItems"] >= 5


def test_a_blank_page_fails_the_screenshot_check(tmp_path):
    """Negative control: an empty page has no ink and no text lines."""
    page = tmp_path / "blank.html"
    page.write_text("<!DOCTYPE html><html><body></body></html>")
    ink, lines = _ink(_screenshot(page.as_uri(), tmp_path / "blank.png"))
    assert ink == 0.0 and lines == 0
