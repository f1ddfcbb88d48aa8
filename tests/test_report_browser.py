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

import pytest

from robust_ascent.report.paper_figures import FIGURES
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
  };
  const out = document.createElement("pre");
  out.id = "probe-result";
  out.textContent = JSON.stringify(result);
  document.body.appendChild(out);
});
</script>
"""


def _probe(page: Path, inject: str = "") -> dict[str, Any]:
    """Open ``page`` with the probe (and ``inject``) appended, in headless Chromium at
    600 px wide; the probe's findings."""
    text = page.read_text()
    probed = page.with_name(f"probe-{page.name}")
    probed.write_text(text.replace("</body>", inject + PROBE + "</body>"))
    assert CHROMIUM is not None
    with tempfile.TemporaryDirectory() as profile:
        done = subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={profile}", "--window-size=600,900",
             "--host-resolver-rules=MAP * ~NOTFOUND", "--virtual-time-budget=5000",
             "--dump-dom", probed.as_uri()],
            capture_output=True, text=True, timeout=120)
    found = re.search(r'<pre id="probe-result">(.*?)</pre>', done.stdout, flags=re.S)
    assert found is not None, f"no probe result; chromium said: {done.stderr[-2000:]}"
    return json.loads(html.unescape(found.group(1)))


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> QuickReport:
    return quick_reproduction(tmp_path_factory)


@pytest.fixture(scope="module")
def probed(report: QuickReport) -> dict[str, Any]:
    return _probe(report.folder / "report.html")


def test_every_image_decodes(probed):
    images = probed["images"]
    assert len(images) == len(FIGURES)
    broken = [img["alt"][:60] for img in images if not img["complete"] or img["width"] <= 0]
    assert broken == []
    assert all(img["src"].startswith("data:image/png;base64,") for img in images)


def test_nothing_outside_the_file_is_requested(probed):
    assert probed["referenced"] == []
    assert probed["fetched"] == []


def test_summary_and_target_lines_are_shown(probed):
    assert probed["headings"][1] == "Summary"
    assert "Feasible designs" in probed["summary"]
    assert "quick run: not the paper's settings" in probed["title"]
    captions = {c.split(":")[0]: c for c in probed["captions"]}
    for figure in ("Figure 6", "Figure 7", "Figure 8", "Figure 9", "Figure 11", "Figure 12",
                   "Figure 15"):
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
    assert len(found["images"]) == len(FIGURES) + 3
    assert "http://example.invalid/x.png" in found["referenced"]
    assert any(u.startswith("file://") and u.endswith(beside) for u in found["referenced"])
    assert "http://example.invalid/x.png" in found["fetched"]
