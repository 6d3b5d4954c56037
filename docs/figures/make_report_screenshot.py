"""Screenshot of a bench report page (report.html) in headless Chromium, driven by Playwright.

    swarmsearch bench arenas-quick --seeds 2 --duration 60 --replays --out runs/bench-report
    python docs/figures/make_report_screenshot.py runs/bench-report/report.html docs/figures/bench-report.png \
        --sort coverage --descending --robots 8

``--sort`` clicks that header of the first table (``--descending``: twice, the other way);
``--filter`` types into the text box, ``--planner``/``--robots``/``--scenario`` pick the selects; the
picture is the top ``--height`` pixels of the page (``--full`` for all of it).
``--chromium`` names the browser (default /usr/bin/chromium, ``apt-get install chromium``). The page
is opened with every request but its own file refused, as tests/test_report_html.py does.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from make_replay_screenshot import offline_page  # this folder's script: run as written beside it


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("page", type=Path)
    p.add_argument("png", type=Path)
    p.add_argument("--sort", default=None, metavar="HEADER", help="click this header of the first table")
    p.add_argument("--descending", action="store_true", help="click it twice")
    p.add_argument("--filter", default="", metavar="TEXT")
    p.add_argument("--scenario", default="")
    p.add_argument("--planner", default="")
    p.add_argument("--robots", default="")
    p.add_argument("--full", action="store_true", help="the whole page, not the top --height pixels")
    p.add_argument("--chromium", default="/usr/bin/chromium")
    p.add_argument("--width", type=int, default=1280)
    p.add_argument("--height", type=int, default=900)
    args = p.parse_args()
    with offline_page(args.page, args.chromium, args.width, args.height,
                      "window.swarmsearchReport && window.swarmsearchReport.ready") as page:
        if args.sort:
            header = page.locator("table").first.locator("th", has_text=args.sort).first
            header.click()
            if args.descending:
                header.click()
        for sel, value in (("#f-scenario", args.scenario), ("#f-planner", args.planner), ("#f-robots", args.robots)):
            if value:
                page.select_option(sel, value)
        if args.filter:
            page.fill("#filter", args.filter)
        page.screenshot(path=str(args.png), full_page=args.full)
    print(args.png)


if __name__ == "__main__":
    main()
