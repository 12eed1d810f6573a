"""Look at what a person looks at: headless Chromium screenshots of the site and of report.html.

The site's pages and a campaign's ``report.html`` are read by people in a browser, so they are
checked in one: each page is rendered by headless Chromium (``chromium --headless --screenshot``)
into a PNG, and the PNG is tested for what a broken page loses first.  A site page whose CSS did
not load has no coloured header bar; a blank page is white below it.  Whether every picture of a
page (the site's figures, the report's inline PNG charts) decoded is asked of the browser itself:
a load handler counts the images with a natural width.  ``tests/docs/test_browser.py`` runs these
checks (it skips when no Chromium is installed; ``.ci/run`` installs one when it can).

    python tools/browser_shots.py --site SITE_DIR [--report report.html] --out DIR

writes ``DIR/<page>.png`` for every page of :data:`SITE_PAGES` (and ``DIR/report.png``) to be
looked at, and prints one line per screenshot with what was checked.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: Pages a newcomer meets first (the site's URI without ``index.html``).
SITE_PAGES: tuple[str, ...] = (
    "",
    "getting-started/",
    "howto/own-tcu/",
    "reference/keys/",
    "reference/cli/",
    "tcu-description/",
)

#: Material's default primary colour (indigo), which paints the header bar once its CSS loads.
MATERIAL_HEADER_RGB = (63, 81, 181)

#: No host name resolves: the browser loads the files it is given and sends nothing anywhere.
_OFFLINE = "--host-resolver-rules=MAP * ~NOTFOUND"

_BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


class BrowserError(RuntimeError):
    """Chromium is missing, failed, or rendered a page that fails its check."""


@dataclass(frozen=True)
class Shot:
    """One rendered page: where it came from and the PNG it became."""

    url: str
    png: Path
    width: int
    height: int


def find_browser() -> str | None:
    """The first headless-capable Chromium on PATH, or None."""
    for name in _BROWSERS:
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot(browser: str, url: str, png: Path, *, width: int = 1280, height: int = 1000) -> Shot:
    """Render ``url`` in a fresh headless Chromium profile into ``png``.

    A throw-away ``--user-data-dir`` keeps runs independent (no cache, no profile lock shared
    with another test worker); ``--no-sandbox`` because CI runs as root.
    """
    png.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="hil-chromium-") as profile:
        done = subprocess.run(
            [browser, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             "--no-first-run", "--disable-extensions", f"--user-data-dir={profile}", _OFFLINE,
             f"--window-size={width},{height}", f"--screenshot={png}", url],
            capture_output=True, text=True, timeout=120,
        )
    if done.returncode != 0 or not png.is_file():
        tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or ["no output"]
        raise BrowserError(f"{url}: chromium exited {done.returncode}: {tail[0]}")
    size = _png_size(png)
    return Shot(url, png, *size)


def _png_size(png: Path) -> tuple[int, int]:
    from PIL import Image

    with Image.open(png) as image:
        return image.size


def _pixels(png: Path) -> Any:
    """The screenshot as an (N, 3) array of RGB rows, top row first."""
    import numpy as np
    from PIL import Image

    with Image.open(png) as image:
        return np.asarray(image.convert("RGB"), dtype=np.int16).reshape(-1, 3)


def _share(pixels: Any, colour: tuple[int, int, int], tolerance: int = 12) -> float:
    """The share of pixels within ``tolerance`` of ``colour`` in every channel."""
    if len(pixels) == 0:
        return 0.0
    near = (abs(pixels - colour) <= tolerance).all(axis=1)
    return float(near.mean())


def hex_rgb(colour: str) -> tuple[int, int, int]:
    """``#rrggbb`` as an RGB triple."""
    value = colour.lstrip("#")
    return int(value[0:2], 16), int(value[2:4], 16), int(value[4:6], 16)


def check_site_page(shot: Shot) -> str:
    """The page's CSS loaded (header bar in Material's colour) and it is not blank."""
    pixels = _pixels(shot.png)
    header = pixels[: shot.width * 40]  # the top 40 rows: Material's header is 48 px high
    if _share(header, MATERIAL_HEADER_RGB) < 0.5:
        raise BrowserError(f"{shot.url}: no header bar in the theme's colour: the CSS did not load")
    body = pixels[shot.width * 60:]
    white = _share(body, (255, 255, 255))
    if white > 0.995:
        raise BrowserError(f"{shot.url}: the page below the header is blank")
    return f"{shot.url}: {shot.width}x{shot.height}, header styled, {100 * (1 - white):.1f} % inked"


def check_picture(shot: Shot, *, min_colours: int = 200) -> str:
    """A page that carries a plot shows it: many distinct colours (anti-aliased lines, legends),
    where text on white alone has few."""
    import numpy as np

    distinct = len(np.unique(_pixels(shot.png), axis=0))
    if distinct < min_colours:
        raise BrowserError(f"{shot.url}: {distinct} colours: its picture did not render")
    return f"{shot.url}: {distinct} distinct colours (the picture rendered)"


_IMAGE_PROBE = (
    "<script>window.addEventListener('load',()=>{const i=[...document.images];"
    "document.body.setAttribute('data-hil-images',"
    "i.filter(x=>x.complete&&x.naturalWidth>0).length+'/'+i.length)})</script>"
)


def images_loaded(browser: str, page: Path) -> tuple[int, int]:
    """(decoded, total) of the page's ``<img>`` elements, as the browser saw them after load.

    A copy of the page beside it (so its relative links resolve the same) carries a load
    handler that counts the images with a natural width; ``--dump-dom`` prints the DOM it
    annotated.  A data-URI figure that does not decode and a picture whose file is missing both
    count as not loaded.
    """
    text = page.read_text(encoding="utf-8")
    if "</body>" not in text:
        raise BrowserError(f"{page}: no </body>: not an HTML page")
    probe = page.with_name(f"_hil_probe_{page.name}")
    probe.write_text(text.replace("</body>", _IMAGE_PROBE + "</body>", 1), encoding="utf-8")
    try:
        with tempfile.TemporaryDirectory(prefix="hil-chromium-") as profile:
            done = subprocess.run(
                [browser, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", _OFFLINE,
                 f"--user-data-dir={profile}", "--virtual-time-budget=10000", "--dump-dom",
                 probe.as_uri()],
                capture_output=True, text=True, timeout=120,
            )
    finally:
        probe.unlink(missing_ok=True)
    found = re.search(r'data-hil-images="(\d+)/(\d+)"', done.stdout)
    if done.returncode != 0 or found is None:
        raise BrowserError(f"{page}: chromium exited {done.returncode} without counting images")
    return int(found.group(1)), int(found.group(2))


def check_images(browser: str, page: Path, *, at_least: int = 1) -> str:
    """Every picture of the page decoded in the browser, and there are ``at_least`` of them."""
    loaded, total = images_loaded(browser, page)
    if total < at_least:
        raise BrowserError(f"{page}: {total} images, expected at least {at_least}")
    if loaded != total:
        raise BrowserError(f"{page}: {total - loaded} of {total} images did not render")
    return f"{page.name}: {loaded}/{total} images rendered"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--site", type=Path, required=True,
                        help="a built site (mkdocs build -d DIR)")
    parser.add_argument("--report", type=Path, help="a campaign's report.html")
    parser.add_argument("--out", type=Path, required=True, help="folder for the PNGs")
    args = parser.parse_args(argv)
    browser = find_browser()
    if browser is None:
        print("browser_shots: no Chromium on PATH (apt-get install chromium)", file=sys.stderr)
        return 2
    try:
        for page in SITE_PAGES:
            name = page.strip("/").replace("/", "_") or "index"
            shot = screenshot(browser, (args.site / page / "index.html").resolve().as_uri(),
                              args.out / f"{name}.png")
            print(check_site_page(shot))
            print(check_images(browser, args.site / page / "index.html", at_least=0))
        if args.report is not None:
            screenshot(browser, args.report.resolve().as_uri(), args.out / "report.png",
                       height=2400)
            print(check_images(browser, args.report))
    except BrowserError as exc:
        print(f"browser_shots: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
