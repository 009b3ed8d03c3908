"""Open a local HTML page in headless Chromium (Debian's ``chromium``) through Playwright.

Usage::

    from browser import find_chromium, inspect_page
    page = inspect_page(path, sections=("certificates", "warnings"))
    assert not page.console_errors and page.images_decoded == page.images

Playwright drives the system Chromium (``executable_path``); it downloads no
browser. ``CHROMIUM`` overrides the executable. Without Chromium or Playwright
:func:`inspect_page` raises :class:`BrowserNotFound`, whose message names what is
missing and how to install it; the browser tests fail with it (they never skip).
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "INSTALL_CHROMIUM",
    "INSTALL_PLAYWRIGHT",
    "BrowserNotFound",
    "PageReport",
    "find_chromium",
    "inspect_page",
    "pixel_stats",
]


#: How to get the system browser the tests drive (what .ci/run does when it is missing).
INSTALL_CHROMIUM = (
    "install Debian's package chromium (apt-get install -y chromium; .ci/run does this), "
    "or set CHROMIUM=/path/to/chromium"
)
INSTALL_PLAYWRIGHT = (
    'install the test extras: python3 -m pip install -e ".[test,docs]" (Playwright drives '
    "the system Chromium; no `playwright install` browser download is needed)"
)


class BrowserNotFound(RuntimeError):
    """No Chromium or no Playwright: the message says which and how to install it.

    The browser tests fail with it, locally as in CI.
    """


@dataclass
class PageReport:
    """What the browser saw."""

    console_errors: list[str] = field(default_factory=list)
    page_errors: list[str] = field(default_factory=list)
    requests: list[str] = field(default_factory=list)
    images: int = 0
    images_decoded: int = 0
    image_sizes: list[tuple[int, int]] = field(default_factory=list)
    sections: dict[str, bool] = field(default_factory=dict)
    first_screen: list[tuple[str, str]] = field(default_factory=list)
    first_screen_text: str = ""
    title: str = ""
    overflow_x_px: int = 0  # page width beyond the viewport (> 0: a horizontal scroll bar)
    screenshot: bytes = b""
    pdf: bytes = b""


def find_chromium() -> str:
    """Path of the Chromium executable (``$CHROMIUM``, else chromium on PATH)."""
    for cand in (os.environ.get("CHROMIUM"), "chromium", "chromium-browser"):
        if cand and (path := shutil.which(cand)):
            return path
    raise BrowserNotFound(
        "the browser tests need Chromium, and no chromium executable was found "
        f"($CHROMIUM, chromium or chromium-browser on PATH): {INSTALL_CHROMIUM}"
    )


_IMAGES_JS = """async () => {
  const imgs = Array.from(document.images);
  const res = await Promise.all(imgs.map(async (im) => {
    try { await im.decode(); } catch (e) { return [false, 0, 0]; }
    return [im.complete && im.naturalWidth > 0, im.naturalWidth, im.naturalHeight];
  }));
  return res;
}"""


_FIRST_SCREEN_JS = """() => {
  const h = window.innerHeight;
  const shown = (el) => {
    const r = el.getBoundingClientRect();
    return r.width > 0 && r.height > 0 && r.top >= 0 && r.bottom <= h;
  };
  const keys = Array.from(document.querySelectorAll('[data-key]')).filter(shown)
    .map((el) => [el.getAttribute('data-key'), el.innerText.trim()]);
  const text = Array.from(document.querySelectorAll('h1, h2, h3, .card, .badge')).filter(shown)
    .map((el) => el.innerText.trim()).join('\\n');
  return [keys, text];
}"""


def inspect_page(
    path: str | Path, *, sections: tuple[str, ...] = (), pdf: bool = False, width: int = 1200
) -> PageReport:
    """Load ``path``, collect console errors, requests, image decoding, a full-page screenshot."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        raise BrowserNotFound(
            f"the browser tests need the Python package playwright ({exc}): {INSTALL_PLAYWRIGHT}"
        ) from exc
    exe = find_chromium()
    rep = PageReport()
    url = Path(path).resolve().as_uri()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe, args=["--no-sandbox"])
        try:
            page = browser.new_page(viewport={"width": width, "height": 900})
            page.on(
                "console",
                lambda m: (
                    rep.console_errors.append(m.text) if m.type in ("error", "warning") else None
                ),
            )
            page.on("pageerror", lambda e: rep.page_errors.append(str(e)))
            page.on("request", lambda r: rep.requests.append(r.url))
            page.goto(url, wait_until="load")
            decoded = page.evaluate(_IMAGES_JS)
            rep.images = len(decoded)
            rep.images_decoded = sum(1 for ok, _, _ in decoded if ok)
            rep.image_sizes = [(w, h) for _, w, h in decoded]
            for sec in sections:
                rep.sections[sec] = page.locator(f"section#{sec}").count() == 1 and bool(
                    page.locator(f"section#{sec}").is_visible()
                )
            # what a reader sees without scrolling: the data-key elements and card texts
            # wholly inside the first viewport (900 px high)
            keys, text = page.evaluate(_FIRST_SCREEN_JS)
            rep.first_screen = [(str(k), str(v)) for k, v in keys]
            rep.first_screen_text = str(text)
            rep.title = page.title()
            rep.overflow_x_px = int(
                page.evaluate(
                    "() => document.documentElement.scrollWidth"
                    " - document.documentElement.clientWidth"
                )
            )
            rep.screenshot = page.screenshot(full_page=True)
            if pdf:
                page.emulate_media(media="print")
                rep.pdf = page.pdf(format="A4", print_background=True)
        finally:
            browser.close()
    return rep


def pixel_stats(png: bytes) -> tuple[float, float]:
    """(standard deviation of the grey levels, fraction of non-white pixels) of a PNG."""
    import io

    import numpy as np
    from PIL import Image

    grey = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)
    return float(grey.std()), float(np.mean(grey < 245))
