"""The browser of the page tests: the distribution's Chromium driven by Playwright (skipped, saying why,
where either is missing), and a page opened offline, every request outside its own folder refused and
recorded with the console errors."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterator

import pytest

CHROMIUM = os.environ.get("SWARMSEARCH_CHROMIUM", "/usr/bin/chromium")


def chromium() -> Iterator:
    """A launched headless Chromium, closed after (for a module-scoped fixture to yield from)."""
    if not Path(CHROMIUM).is_file():
        pytest.skip(f"no Chromium at {CHROMIUM} (apt-get install chromium; .ci/run installs it)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright is not installed (pip install playwright; it is in the dev extra)")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


def open_offline(browser, path: Path, allowed: str, ready: str):
    """``path`` opened in a new 1280 x 900 page that may load only URLs starting with ``allowed`` (and
    ``data:``); the others are refused and listed in ``page.requests``, console errors and page errors in
    ``page.errors``. Returns once the JavaScript expression ``ready`` is true."""
    p = browser.new_page(viewport={"width": 1280, "height": 900})
    p.requests, p.errors = [], []

    def route(r):
        if r.request.url.startswith(allowed) or r.request.url.startswith("data:"):
            return r.continue_()
        p.requests.append(r.request.url)
        return r.abort()

    p.route("**/*", route)
    p.on("console", lambda m: p.errors.append(m.text) if m.type == "error" else None)
    p.on("pageerror", lambda e: p.errors.append(str(e)))
    p.goto(path.resolve().as_uri())
    p.wait_for_function(ready)
    return p
