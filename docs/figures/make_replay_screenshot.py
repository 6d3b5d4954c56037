"""Screenshot of a replay page in headless Chromium (the distribution's browser, driven by Playwright).

    swarmsearch run yard-team --html runs/yard-team.html
    python docs/figures/make_replay_screenshot.py runs/yard-team.html docs/figures/replay.png --at 95

``--at`` seeks the page to that time [s] first; ``--chromium`` names the browser (default
/usr/bin/chromium, ``apt-get install chromium``). The page is opened with every request but its own
file refused, as tests/test_replay.py does.
"""

from __future__ import annotations

import argparse
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("page", type=Path)
    p.add_argument("png", type=Path)
    p.add_argument("--at", type=float, default=None, help="seek to this time [s]")
    p.add_argument("--chromium", default="/usr/bin/chromium")
    p.add_argument("--width", type=int, default=1280)
    p.add_argument("--height", type=int, default=860)
    args = p.parse_args()
    with offline_page(args.page, args.chromium, args.width, args.height,
                      "window.swarmsearch && window.swarmsearch.ready") as page:
        if args.at is not None:
            page.evaluate(f"window.swarmsearch.seek({args.at})")
        page.screenshot(path=str(args.png), full_page=True)
    print(args.png)


@contextmanager
def offline_page(path: Path, chromium: str, width: int, height: int, ready: str) -> Iterator:
    """The page ``path`` in headless Chromium, every request but its own file refused, once the
    JavaScript expression ``ready`` is true (also used by make_report_screenshot.py)."""
    from playwright.sync_api import sync_playwright

    url = path.resolve().as_uri()
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": width, "height": height})
        page.route("**/*", lambda route: route.continue_() if route.request.url == url or
                   route.request.url.startswith("data:") else route.abort())
        page.goto(url)
        page.wait_for_function(ready)
        try:
            yield page
        finally:
            browser.close()


if __name__ == "__main__":
    main()
