"""The bench's report.html (swarmsearch.bench.report_html) and ``bench --replays``, checked in a real
browser: the distribution's Chromium driven by Playwright, as tests/test_replay.py does (the browser
tests skip, saying why, only where either is missing)."""

from __future__ import annotations

import json
import re

import pytest

from _browser import chromium, open_offline
from test_bench import SCENARIO
from swarmsearch.cli import main

PLANNERS = ["random_walk", "lawnmower"]


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    """A two-scenario bench with replays: its output folder."""
    d = tmp_path_factory.mktemp("report")
    (d / "tiny.toml").write_text(SCENARIO.format(dt=0.05, osc="random_walk"))  # the bench tests' square room
    (d / "coarse.toml").write_text(SCENARIO.format(dt=0.2, osc="random_walk").replace('"tiny"', '"coarse"'))
    (d / "small.toml").write_text(f'name = "small"\nscenarios = ["tiny.toml", "coarse.toml"]\nplanners = {PLANNERS}\n'
                                  'robots = [1, 2]\nseeds = 2\nduration = 20.0\n'.replace("'", '"'))
    out = d / "out"
    assert main(["bench", str(d / "small.toml"), "--executor", "serial", "--out", str(out), "--replays",
                 "--quiet"]) == 0
    return out


def _md_tables(text: str) -> dict[str, list[list[str]]]:
    """``{scenario: rows of cells}`` of report.md's first table under each ``## scenario``."""
    tables, scen = {}, None
    for line in text.splitlines():
        if line.startswith("## "):
            scen = line[3:].strip()
        elif scen and line.startswith("| ") and not line.startswith("| planner") and scen not in ("Failed runs",):
            tables.setdefault(scen, []).append([c.strip() for c in line.strip().strip("|").split("|")])
        elif scen and tables.get(scen) and not line.strip():
            scen = None  # the end of the scenario's first table
    return tables


def test_the_page_is_one_file_beside_report_md(bench):
    text = (bench / "report.html").read_text(encoding="utf-8")
    assert (bench / "report.md").is_file()
    assert "<script src" not in text and "<link rel=\"stylesheet\"" not in text
    assert "http://" not in text and "https://" not in text
    assert re.findall(r'<img src="([^"]{0,15})', text) == ["data:image/png;"] * len(list((bench / "figures").glob("*.png")))


def test_the_replays_are_the_rows_own_runs(bench):
    rows = json.loads((bench / "results.json").read_text())["runs"]
    first = [r for r in rows if r["seed"] == 0]
    assert len(first) == 2 * len(PLANNERS) * 2
    for r in first:
        name = f"{r['scenario']}-{r['planner']}-{r['robots']}"
        summary = json.loads((bench / "replays" / name / "summary.json").read_text())
        assert summary["seed"] == r["seed_value"] and summary["scenario_hash"] == r["scenario_hash"]
        assert summary["coverage"][0] == r["coverage"] and summary["envs"][0]["coverage"] == r["coverage"]
        assert (bench / "replays" / f"{name}.html").stat().st_size > 10_000
    assert len(list((bench / "replays").glob("*.html"))) == len(first)


# ---------------------------------------------------------------------- in the browser
@pytest.fixture(scope="module")
def browser():
    yield from chromium()


@pytest.fixture
def page(browser, bench):
    """report.html, opened with every request but the bench folder's own files refused and recorded."""
    p = open_offline(browser, bench / "report.html", bench.resolve().as_uri() + "/",
                     "window.swarmsearchReport && window.swarmsearchReport.ready === true")
    yield p
    assert p.requests == [] and p.errors == []
    p.close()


def _column(page, table: int, header: str, *, visible: bool = True) -> list[str]:
    return page.evaluate("""([t, h, visible]) => {
        const table = document.querySelectorAll('section.scenario table')[t];
        const col = [...table.tHead.rows[0].cells].findIndex(c => c.textContent === h);
        return [...table.tBodies[0].rows].filter(r => !r.classList.contains('none') && (!visible || !r.hidden))
            .map(r => r.cells[col].textContent); }""", [table, header, visible])


def _values(page, table: int, header: str) -> list[float | None]:
    return page.evaluate("""([t, h]) => {
        const table = document.querySelectorAll('section.scenario table')[t];
        const col = [...table.tHead.rows[0].cells].findIndex(c => c.textContent === h);
        return [...table.tBodies[0].rows].filter(r => !r.classList.contains('none'))
            .map(r => { const v = parseFloat(r.cells[col].dataset.v); return isNaN(v) ? null : v; }); }""", [table, header])


def test_the_tables_hold_report_md_s_numbers(page, bench):
    md = _md_tables((bench / "report.md").read_text(encoding="utf-8"))
    shown = page.evaluate("""() => [...document.querySelectorAll('section.scenario')].map(s => [s.dataset.scenario,
        [...s.querySelector('table').tBodies[0].rows].filter(r => !r.classList.contains('none'))
            .map(r => [...r.cells].map(c => c.textContent))])""")
    assert [s for s, _ in shown] == ["tiny", "coarse"] == list(md)
    for scen, rows in shown:
        assert [r[:2] + r[3:] for r in rows] == md[scen]  # the same cells, the replay column apart
        assert [r[2] for r in rows] == ["seed 0"] * len(rows)


def test_clicking_a_header_sorts_the_rows(page):
    before = _column(page, 0, "planner")
    page.locator("section.scenario").first.locator("th", has_text="coverage").first.click()
    up = _values(page, 0, "coverage")
    assert len(up) == 4 and None not in up and up == sorted(up) and up != _values(page, 1, "coverage")
    assert page.locator("section.scenario").first.locator("th", has_text="coverage").first \
        .get_attribute("aria-sort") == "ascending"
    page.locator("section.scenario").first.locator("th", has_text="coverage").first.click()
    assert _values(page, 0, "coverage") == sorted(up, reverse=True)
    page.locator("section.scenario").first.locator("th", has_text="planner").first.click()
    names = _column(page, 0, "planner")
    assert names == sorted(names) and sorted(names) == sorted(before)
    # a column with cells without a value: those go last, either way
    t1 = page.locator("section.scenario").first.locator("th", has_text="t first [s]").first
    for _ in range(2):
        t1.click()
        v = _values(page, 0, "t first [s]")
        known = [x for x in v if x is not None]
        assert v == known + [None] * (len(v) - len(known))


def test_the_filters_hide_rows(page):
    total = page.evaluate("window.swarmsearchReport.shown()")
    assert total == 8 and page.text_content("#shown") == "8 of 8 rows shown"
    page.fill("#filter", "lawn")
    assert page.evaluate("window.swarmsearchReport.shown()") == 4
    assert set(_column(page, 0, "planner")) == {"lawnmower"} and len(_column(page, 0, "planner", visible=False)) == 4
    page.fill("#filter", "")
    page.select_option("#f-robots", "2")
    assert set(_column(page, 0, "robots")) == {"2"} and set(_column(page, 1, "robots")) == {"2"}
    page.select_option("#f-scenario", "coarse")
    assert page.locator("section.scenario[data-scenario=tiny]").is_hidden()
    assert page.locator("section.scenario[data-scenario=coarse]").is_visible()
    assert page.text_content("#shown") == "2 of 8 rows shown"
    page.select_option("#f-planner", "lawnmower")
    assert _column(page, 1, "planner") == ["lawnmower"]
    page.fill("#filter", "no such text")
    assert page.locator("section.scenario[data-scenario=coarse] tr.none").is_visible()


def test_the_plots_are_images_that_decoded(page, bench):
    sizes = page.evaluate("() => [...document.images].map(i => [i.complete, i.naturalWidth, i.naturalHeight])")
    assert len(sizes) == len(list((bench / "figures").glob("*.png"))) >= 4
    assert all(ok and w > 100 and h > 100 for ok, w, h in sizes), sizes


def test_a_replay_link_opens_the_runs_page(page, bench):
    links = page.evaluate("() => [...document.querySelectorAll('a')].map(a => a.getAttribute('href'))")
    assert len(links) == 8 and all(h.startswith("replays/") and h.endswith(".html") for h in links)
    for h in links:
        assert (bench / h).is_file(), h
    page.locator("section.scenario").first.locator("a").first.click()
    page.wait_for_function("window.swarmsearch && window.swarmsearch.ready === true")
    assert page.url.startswith((bench / "replays").resolve().as_uri())
