"""The site and a campaign's report.html, looked at in a real browser (headless Chromium).

What a person reads is checked where they read it: each page is rendered to a PNG by headless
Chromium and the PNG is held to what a broken page loses first (the theme's styled header, the
picture, the report's inline figures drawn in the verdict colours).  tools/browser_shots.py does
the rendering and the checks; ``python tools/browser_shots.py --site DIR --report FILE --out DIR``
writes the same PNGs for a person.  Skipped when no Chromium is installed (``.ci/run`` installs
one where apt-get can)."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
import browser_shots  # noqa: E402

BROWSER = browser_shots.find_browser()
needs_browser = pytest.mark.skipif(
    BROWSER is None, reason="no Chromium on PATH (apt-get install chromium)"
)


@needs_browser
@pytest.mark.parametrize("page", browser_shots.SITE_PAGES)
def test_site_page_renders_styled(site: Path, page: str, tmp_path: Path) -> None:
    assert BROWSER is not None
    url = (site / page / "index.html").as_uri()
    shot = browser_shots.screenshot(BROWSER, url, tmp_path / "page.png")
    assert (shot.width, shot.height) == (1280, 1000)
    browser_shots.check_site_page(shot)


def test_site_fetches_nothing_from_the_network(site: Path) -> None:
    """Stylesheets, scripts and fonts are the site's own files: it reads offline, and rendering
    it in the tests sends no traffic (Material's Google Fonts are off in mkdocs.yml)."""
    remote = re.compile(r"<(?:link|script)\b[^>]*\b(?:href|src)=[\"']?(?:https?:)?//", re.I)
    for page in site.rglob("*.html"):
        found = remote.search(page.read_text(encoding="utf-8"))
        assert found is None, f"{page.relative_to(site)}: {found.group(0) if found else ''}"


@needs_browser
def test_front_page_shows_its_picture(site: Path, tmp_path: Path) -> None:
    assert BROWSER is not None
    shot = browser_shots.screenshot(BROWSER, (site / "index.html").as_uri(), tmp_path / "index.png")
    browser_shots.check_picture(shot)
    browser_shots.check_images(BROWSER, site / "index.html")


@needs_browser
def test_a_missing_picture_is_seen(site: Path, tmp_path: Path) -> None:
    assert BROWSER is not None
    page = (site / "index.html").read_text(encoding="utf-8")
    (tmp_path / "index.html").write_text(page, encoding="utf-8")  # its img/ folder is not here
    with pytest.raises(browser_shots.BrowserError, match="1 of 1 images did not render"):
        browser_shots.check_images(BROWSER, tmp_path / "index.html")


@needs_browser
def test_a_broken_stylesheet_is_seen(site: Path, tmp_path: Path) -> None:
    """The check is not blind: the same page with its CSS links cut fails it."""
    assert BROWSER is not None
    page = (site / "index.html").read_text(encoding="utf-8")
    broken = tmp_path / "site"
    broken.mkdir()
    page = page.replace('rel="stylesheet"', 'rel="x-none"')
    (broken / "index.html").write_text(page, encoding="utf-8")
    shot = browser_shots.screenshot(BROWSER, (broken / "index.html").as_uri(), tmp_path / "b.png")
    with pytest.raises(browser_shots.BrowserError, match="CSS did not load"):
        browser_shots.check_site_page(shot)


BASE = """\
scenario: shot_base
description: a 2 s launch, the browser test's campaign base
duration_s: 2
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.3, brake_pressure_bar: 0}
  - {at_s: 0.4, pedal_pct: 40}
checks:
  - name: moving
    metric: vmax_kmh
    at_least: 4
"""

CAMPAIGN = """\
campaign: shots
description: the brake released or held over a short launch; held, it fails 'moving'
base: base.yaml
seed: 1
parameters:
  brake:
    path: timeline[1].brake_pressure_bar
    values: [0, 30]
design: grid
"""


@needs_browser
def test_campaign_report_renders_its_figures(tmp_path: Path) -> None:
    assert BROWSER is not None
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "campaign.yaml").write_text(textwrap.dedent(CAMPAIGN))
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "hil", "campaign", str(tmp_path / "campaign.yaml"), "--workers", "1",
         "--out", str(out), "--no-progress"],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 1, done.stdout + done.stderr  # one variant passes, one fails
    report = out / "report.html"
    shot = browser_shots.screenshot(BROWSER, report.as_uri(), tmp_path / "r.png", height=2400)
    assert shot.height == 2400
    html = report.read_text(encoding="utf-8")
    figures = html.count("<img ")  # the pass/fail map, margin and metric charts, worst variants
    assert figures >= 4
    assert f"{figures}/{figures}" in browser_shots.check_images(BROWSER, report, at_least=4)
    broken = html.replace("data:image/png;base64,iVBOR", "data:image/png;base64,AAAA")
    (tmp_path / "broken.html").write_text(broken, encoding="utf-8")
    with pytest.raises(browser_shots.BrowserError, match="images did not render"):
        browser_shots.check_images(BROWSER, tmp_path / "broken.html")
