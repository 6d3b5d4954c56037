"""``report.html``: the bench report as one self-contained page, with sortable, filterable tables.

The page holds the numbers of ``report.md`` (the same cells, made by the same functions of
:mod:`.report`), the figures inline (PNG as base64 ``data:`` URIs), its style and a small script of its
own; it makes no request to the network. Click a column's header to sort its table by it (again:
the other way; a cell without a value goes last either way); the text box keeps the rows that hold
its text, the selects a scenario, a planner and a team size. Where the bench wrote replay pages
(``bench --replays``, :mod:`.replays`), each row of a scenario table links its first seed's page.

For tests the page sets ``window.swarmsearchReport = {ready: true, shown()}``; ``shown()`` counts the
rows the filters keep.
"""

from __future__ import annotations

import base64
import html
import math
import re
from pathlib import Path

from .report import TABLE_METRICS, body_table, describe_body, format_cell, patrol_columns
from .store import atomic_write

__all__ = ["write_report_html", "render_report_html"]

_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")

_STYLE = """
:root { color-scheme: light; --line: #d0d4da; --head: #eef1f5; --muted: #5b6470; }
* { box-sizing: border-box; }
body { font: 13px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0; color: #1d232b; }
header, main { max-width: 1400px; margin: 0 auto; padding: 0 20px; }
header { padding-top: 16px; }
h1 { font-size: 22px; margin: 8px 0; } h2 { font-size: 18px; margin: 28px 0 8px; }
h3 { font-size: 15px; margin: 18px 0 6px; }
p { margin: 6px 0; } code { background: #f2f4f7; padding: 0 3px; border-radius: 3px; }
#controls { position: sticky; top: 0; z-index: 2; background: #fff; border-bottom: 1px solid var(--line);
  padding: 8px 20px; display: flex; flex-wrap: wrap; gap: 10px; align-items: center; }
#controls label { color: var(--muted); }
#controls input, #controls select { font: inherit; padding: 3px 6px; }
#filter { width: 18em; }
#shown { color: var(--muted); margin-left: auto; }
.scroll { overflow-x: auto; }
table { border-collapse: collapse; margin: 4px 0 10px; font-variant-numeric: tabular-nums; }
th, td { border: 1px solid var(--line); padding: 2px 6px; text-align: right; white-space: nowrap; }
th { background: var(--head); position: relative; }
th.sortable { cursor: pointer; user-select: none; padding-right: 18px; }
th.sortable:hover { background: #e1e6ee; }
th.sortable::after { content: "\\2195"; position: absolute; right: 4px; color: #9aa3ad; font-size: 11px; }
th[aria-sort="ascending"]::after { content: "\\25B2"; color: #1d232b; }
th[aria-sort="descending"]::after { content: "\\25BC"; color: #1d232b; }
td.text, th.text { text-align: left; }
tbody tr:nth-child(even) { background: #fafbfc; }
tr.none td { color: var(--muted); text-align: left; font-style: italic; }
figure { margin: 10px 0; } figure img { max-width: 100%; height: auto; border: 1px solid var(--line); }
figcaption { color: var(--muted); font-size: 13px; }
.figures { display: flex; flex-wrap: wrap; gap: 12px; align-items: flex-start; }
footer { color: var(--muted); font-size: 12px; margin: 30px 0 20px; }
"""

_SCRIPT = r"""
(function () {
  "use strict";
  var filter = document.getElementById("filter");
  var selects = {scenario: document.getElementById("f-scenario"), planner: document.getElementById("f-planner"),
                 robots: document.getElementById("f-robots")};
  var rows = Array.prototype.slice.call(document.querySelectorAll("table.filterable tbody tr:not(.none)"));

  function value(td, type) {
    if (type === "num") { var v = parseFloat(td.getAttribute("data-v")); return isNaN(v) ? null : v; }
    return td.textContent.trim();
  }
  function sortBy(th) {
    var table = th.closest("table"), body = table.tBodies[0], col = th.cellIndex;
    var type = th.getAttribute("data-type");
    var dir = th.getAttribute("aria-sort") === "ascending" ? -1 : 1;
    table.querySelectorAll("th").forEach(function (h) { h.removeAttribute("aria-sort"); });
    th.setAttribute("aria-sort", dir === 1 ? "ascending" : "descending");
    var keyed = Array.prototype.slice.call(body.rows).filter(function (r) { return !r.classList.contains("none"); })
      .map(function (r, i) { return {row: r, i: i, v: value(r.cells[col], type)}; });
    keyed.sort(function (a, b) {
      if (a.v === null || b.v === null) { return a.v === b.v ? a.i - b.i : (a.v === null ? 1 : -1); }
      var c = type === "num" ? a.v - b.v : a.v.localeCompare(b.v, undefined, {numeric: true});
      return c !== 0 ? dir * c : a.i - b.i;
    });
    keyed.forEach(function (k) { body.appendChild(k.row); });
    var none = body.querySelector("tr.none");
    if (none) { body.appendChild(none); }
  }
  function matches(tr) {
    var text = filter.value.trim().toLowerCase();
    for (var key in selects) {
      var want = selects[key].value;
      if (!want) { continue; }
      var have = (tr.getAttribute("data-" + key) || "").split("\t");
      if (have.indexOf(want) < 0) { return false; }
    }
    return !text || tr.textContent.toLowerCase().indexOf(text) >= 0;
  }
  function apply() {
    var shown = 0;
    rows.forEach(function (tr) { var ok = matches(tr); tr.hidden = !ok; if (ok) { shown += 1; } });
    document.querySelectorAll("table.filterable").forEach(function (t) {
      var none = t.querySelector("tr.none"), any = t.querySelector("tbody tr:not(.none):not([hidden])");
      if (none) { none.hidden = !!any; }
    });
    var scen = selects.scenario.value;
    document.querySelectorAll("section.scenario").forEach(function (s) {
      s.hidden = !!scen && s.getAttribute("data-scenario") !== scen;
    });
    document.getElementById("shown").textContent = shown + " of " + rows.length + " rows shown";
    return shown;
  }
  document.querySelectorAll("th.sortable").forEach(function (th) {
    th.tabIndex = 0;
    th.addEventListener("click", function () { sortBy(th); });
    th.addEventListener("keydown", function (e) { if (e.key === "Enter" || e.key === " ") { e.preventDefault(); sortBy(th); } });
  });
  filter.addEventListener("input", apply);
  for (var key in selects) { selects[key].addEventListener("change", apply); }
  apply();
  window.swarmsearchReport = {ready: true, shown: apply};
})();
"""


def _e(text) -> str:
    return html.escape(str(text), quote=True)


def _sort_value(text: str) -> str:
    """The number a cell's text starts with (``""`` for none: ``–``)."""
    m = _NUMBER.match(text.strip())
    return m.group(0) if m else ""


def _code(text: str) -> str:
    """``text`` escaped, with its backticked spans as ``<code>``."""
    parts = _e(text).split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(parts))


class _Table:
    """One table of the page: its headers, and rows of ``(cells, attributes)``; a cell is ``(text,
    sort value, link)``."""

    def __init__(self, head: list[tuple[str, str]], caption: str = ""):
        self.head = head  # (header, "num" | "text")
        self.rows: list[tuple[list[tuple[str, str, str]], dict]] = []
        self.caption = caption

    def add(self, cells: list, **attrs) -> None:
        self.rows.append(([c if isinstance(c, tuple) else (str(c), _sort_value(str(c)), "") for c in cells], attrs))

    def html(self) -> str:
        out = ['<div class="scroll"><table class="filterable"><thead><tr>']
        for h, kind in self.head:
            out.append(f'<th class="sortable{" text" if kind == "text" else ""}" data-type="{kind}" '
                       f'scope="col">{_e(h)}</th>')
        out.append("</tr></thead><tbody>")
        for cells, attrs in self.rows:
            a = "".join(f' data-{k}="{_e(chr(9).join(v) if isinstance(v, (list, tuple)) else v)}"'
                        for k, v in attrs.items())
            out.append(f"<tr{a}>")
            for (text, v, link), (_, kind) in zip(cells, self.head):
                body = f'<a href="{_e(link)}">{_e(text)}</a>' if link else _e(text)
                out.append(f'<td class="{kind}" data-v="{_e(v)}">{body}</td>' if kind == "num" else
                           f'<td class="text">{body}</td>')
            out.append("</tr>")
        out.append(f'<tr class="none" hidden><td colspan="{len(self.head)}">no row matches the filters</td></tr>')
        out.append("</tbody></table></div>")
        return "".join(out)


def _num(value) -> str:
    return "" if value is None or not math.isfinite(value) else repr(float(value))


def _image(out: Path, rel: str) -> str | None:
    path = Path(out) / rel
    try:
        data = path.read_bytes()
    except OSError:
        return None
    kind = {".png": "image/png", ".svg": "image/svg+xml"}.get(path.suffix.lower(), "image/png")
    return f"data:{kind};base64,{base64.b64encode(data).decode('ascii')}"


def render_report_html(out: Path, rows: list[dict], jobs, suites, summary: dict, figs: dict,
                       replays: dict | None = None, version: str | None = None) -> str:
    """The HTML text of the report (see the module).

    Args:
        out: the bench's folder (the figures are read from it); rows: the bench rows; jobs, suites: the
        bench's; summary: :func:`~swarmsearch.bench.report.summarise` of the rows; figs: ``{scenario:
        [(title, path relative to out)]}``; replays: ``{(scenario, planner, robots): page path relative
        to out}``; version: the package version, for the footer.
    """
    replays = replays or {}
    n_failed = sum(r.get("status") != "ok" for r in rows)
    durations = sorted({j.duration for j in jobs})
    scenarios = list(dict.fromkeys(j.name for j in jobs))
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    teams = sorted({int(r["robots"]) for r in rows})
    variants = list({j.body.name: j.body for j in jobs if getattr(j, "body", None) is not None}.values())
    bodies = [b.name for b in variants]
    body: list[str] = []
    for scen in scenarios:
        body.append(f'<section class="scenario" data-scenario="{_e(scen)}"><h2>{_e(scen)}</h2>')
        by = summary.get(scen, {})
        if not by:
            body.append("<p>No finished run.</p></section>")
            continue
        linked = any((scen, p, n) in replays for p, n in by)
        head = [("planner", "text"), ("robots", "num")] + ([("replay", "text")] if linked else []) + \
               [(h, "num") for _, h, _ in TABLE_METRICS] + [("Koopman t90 [s]", "num"), ("sweep t90 [s]", "num")]
        table = _Table(head)
        ordered = sorted(by.items(), key=lambda kv: (kv[0][1], kv[0][0]))
        for (planner, robots), st in ordered:
            cells = [(planner, "", ""), (str(robots), str(robots), "")]
            if linked:
                page = replays.get((scen, planner, robots))
                cells.append(("seed 0", "", page) if page else ("–", "", ""))
            cells += [(format_cell(st[m], f), _num(st[m][0]) if st[m][2] else "", "") for m, _, f in TABLE_METRICS]
            cells += [(f"{st[m][0]:.1f}", _num(st[m][0]), "") for m in ("koopman_t90", "sweep_t90")]
            table.add(cells, scenario=scen, planner=planner, robots=str(robots))
        body.append(table.html())
        patrol = patrol_columns([r for r in rows if r.get("scenario") == scen and r.get("status") == "ok"])
        if patrol:
            t = _Table([("planner", "text"), ("robots", "num")] + [(h, "num") for _, h, _ in patrol])
            for (planner, robots), st in ordered:
                t.add([(planner, "", ""), (str(robots), str(robots), "")] +
                      [(format_cell(st[m], f), _num(st[m][0]) if st[m][2] else "", "") if m in st else ("–", "", "")
                       for m, _, f in patrol], scenario=scen, planner=planner, robots=str(robots))
            body.append(f"<h3>{_e(scen)}: patrol</h3>{t.html()}")
        if bodies:
            lines = body_table(rows, scen, bodies)
            if lines:
                head_md = [c.strip() for c in lines[0].strip("|").split("|")]
                t = _Table([(h, "text" if i == 0 else "num") for i, h in enumerate(head_md)])
                for line in lines[2:]:
                    cells = [c.strip() for c in line.strip().strip("|").split("|")]
                    t.add([(cells[0], "", "")] + cells[1:], scenario=scen, robots=cells[1],
                          planner=[cells[0]] + [f"{cells[0]}[{b}]" for b in bodies])
                body.append(f"<h3>{_e(scen)}: body variants side by side</h3><p>Each planner with every body "
                            "variant of the suite (" + "; ".join(f"<code>{_e(b.name)}</code>: {_e(describe_body(b))}"
                                                                 for b in variants) + ").</p>" + t.html())
        images = []
        for title, rel in figs.get(scen, []):
            src = _image(out, rel)
            if src is not None:
                images.append(f'<figure><img src="{src}" alt="{_e(scen)}: {_e(title)}">'
                              f"<figcaption>{_e(title)}</figcaption></figure>")
        if images:
            body.append('<div class="figures">' + "".join(images) + "</div>")
        body.append("</section>")
    failed = [r for r in rows if r.get("status") != "ok"]
    if failed:
        t = _Table([("scenario", "text"), ("planner", "text"), ("robots", "num"), ("seed", "num"), ("error", "text")])
        for r in failed:
            t.add([r["scenario"], (r["planner"], "", ""), str(r["robots"]), str(r["seed"]),
                   (str(r.get("error", "")), "", "")], scenario=r["scenario"], planner=r["planner"],
                  robots=str(r["robots"]))
        body.append(f"<section><h2>Failed runs</h2>{t.html()}</section>")
    again = [r for r in rows if int(r.get("attempts") or 1) > 1]
    if again:
        t = _Table([("scenario", "text"), ("planner", "text"), ("robots", "num"), ("seed", "num"),
                    ("attempts", "num"), ("status", "text")])
        for r in again:
            t.add([r["scenario"], (r["planner"], "", ""), str(r["robots"]), str(r["seed"]), str(r["attempts"]),
                   (str(r.get("status")), "", "")], scenario=r["scenario"], planner=r["planner"],
                  robots=str(r["robots"]))
        body.append(f"<section><h2>Runs started again</h2><p>{len(again)} run(s) lost a worker (killed or "
                    "crashed) and were started again; the table counts each once, from the attempt that "
                    f"finished.</p>{t.html()}</section>")

    intro = [f"<p>Suite <strong>{_e(s.name)}</strong>" + (f": {_e(s.description.strip())}" if s.description else "")
             + "</p>" for s in suites]
    intro.append("<p>" + _code(
        f"{len(rows)} of {len(jobs)} runs recorded ({n_failed} failed); simulated "
        f"{', '.join(f'{d:g}' for d in durations)} s per run. Cells: mean ± 95 % interval over the seeds; "
        "`(k/n)`: only k of the n runs reached that event. Reference times to 90 % coverage: Koopman's random "
        "search `A ln10 / (N W v)` and the sweep `0.9 A / (N W v)`, W = 2 r.") +
        (" Replay pages: the first seed of each configuration (<code>bench --replays</code>)." if replays else "")
        + " Click a header to sort a table by it.</p>")

    def options(sel_id: str, label: str, values) -> str:
        opts = "".join(f'<option value="{_e(v)}">{_e(v)}</option>' for v in values)
        return (f'<label for="{sel_id}">{_e(label)}</label> <select id="{sel_id}"><option value="">all</option>'
                f"{opts}</select>")

    controls = ('<div id="controls"><label for="filter">filter</label> '
                '<input id="filter" type="search" placeholder="text in a row, e.g. levy" autocomplete="off"> '
                + options("f-scenario", "scenario", scenarios) + " " + options("f-planner", "planner", planners)
                + " " + options("f-robots", "robots", [str(n) for n in teams]) + ' <span id="shown"></span></div>')
    title = _e(f"{suites[0].name if suites else (scenarios[0] if scenarios else 'bench')} — swarmsearch bench report")
    foot = f"<footer>swarmsearch {_e(version)} bench; the same numbers as report.md beside this page.</footer>" \
        if version else "<footer>The same numbers as report.md beside this page.</footer>"
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{title}</title><link rel=\"icon\" href=\"data:,\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<style>{_STYLE}</style></head>\n<body>\n<header><h1>Benchmark report</h1>{''.join(intro)}</header>\n"
            f"{controls}\n<main>{''.join(body)}{foot}</main>\n<script>{_SCRIPT}</script>\n</body></html>\n")


def write_report_html(out: Path, rows: list[dict], jobs, suites, summary: dict, figs: dict,
                      replays: dict | None = None) -> Path:
    """Write ``out/report.html`` (:func:`render_report_html`) and return its path."""
    from .. import __version__

    path = Path(out) / "report.html"
    atomic_write(path, render_report_html(out, rows, jobs, suites, summary, figs, replays, __version__))
    return path
