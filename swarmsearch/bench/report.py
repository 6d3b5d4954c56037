"""``report.md``: one table per scenario, mean and 95 % interval per planner, team size and metric.

The interval is Student's ``mean ± t(0.975, n − 1) s / sqrt(n)`` over the seeds whose value exists
(a time that was never reached has no value; the count reached is shown as ``k/n``). Each row also
gives the two reference times to 90 % coverage (Koopman's random search and the sweep limit).

A scenario with ``[patrol]`` or ``[[intruders]]`` also gets a patrol table: mean idleness, worst
idleness, the intervals' coefficient of variation and each intruder strategy's detection probability
(:data:`PATROL_METRICS`, ``detect_<strategy>`` columns), where the rows have them.

A suite with body variants (``[[bodies]]``) also gets, per scenario, the planners' coverage, time to
90 % coverage and find times under every variant side by side (:func:`body_table`).

Beside it, ``report.html`` holds the same cells as one self-contained page with sortable, filterable
tables and the figures inline (:mod:`.report_html`).
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from .store import atomic_write

__all__ = ["summarise", "mean_ci", "write_report", "body_table", "patrol_columns", "format_cell", "describe_body",
           "TABLE_METRICS", "BODY_METRICS", "PATROL_METRICS"]

#: (column, header, format) of the report tables.
TABLE_METRICS: tuple[tuple[str, str, str], ...] = (
    ("coverage", "coverage", "{:.3f}"), ("t50", "t50 [s]", "{:.1f}"), ("t90", "t90 [s]", "{:.1f}"),
    ("t99", "t99 [s]", "{:.1f}"), ("targets_found", "targets", "{:.2f}"),
    ("t_first_target", "t first [s]", "{:.1f}"), ("t_all_targets", "t all [s]", "{:.1f}"),
    ("t_all_known", "t known [s]", "{:.1f}"), ("redundancy", "redundancy", "{:.2f}"),
    ("uniformity", "uniformity", "{:.3f}"), ("entropy_rate", "entropy [bit]", "{:.2f}"),
    ("path_length", "path [m]", "{:.0f}"),
)


#: (column, header, format) of the body variants' side-by-side table; the find times only where the
#: scenario has targets.
BODY_METRICS: tuple[tuple[str, str, str], ...] = (
    ("coverage", "coverage", "{:.3f}"), ("t90", "t90 [s]", "{:.1f}"),
    ("t_first_target", "t first [s]", "{:.1f}"), ("t_all_targets", "t all [s]", "{:.1f}"),
)


#: (column, header, format) of the patrol table; then one ``detect_<strategy>`` column per intruder entry.
PATROL_METRICS: tuple[tuple[str, str, str], ...] = (
    ("idleness_mean", "mean idleness [s]", "{:.1f}"), ("idleness_worst", "worst idleness [s]", "{:.1f}"),
    ("interval_cv", "interval CV", "{:.2f}"),
)


def patrol_columns(rows: list[dict]) -> list[tuple[str, str, str]]:
    """The patrol table's columns that some row has: :data:`PATROL_METRICS`, then ``detect_*`` in order."""
    have = {k for r in rows for k in r}
    detect = [k for k in dict.fromkeys(k for r in rows for k in r) if k.startswith("detect_")]
    return [c for c in PATROL_METRICS if c[0] in have] + [(k, f"P(detect) {k[7:]}", "{:.2f}") for k in detect]


def mean_ci(values: list) -> tuple[float, float, int]:
    """``(mean, half-width of the 95 % interval, n)`` of the finite values (NaN when none)."""
    from scipy import stats

    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return float("nan"), float("nan"), 0
    if v.size == 1:
        return float(v[0]), float("nan"), 1
    half = float(stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size))
    return float(v.mean()), half, int(v.size)


def summarise(rows: list[dict]) -> dict:
    """``{scenario: {(planner, robots): {metric: (mean, half, n_with_value, n_ok), ...}}}`` over ok rows."""
    groups: dict = defaultdict(lambda: defaultdict(list))
    for r in rows:
        if r.get("status") == "ok":
            groups[r["scenario"]][(r["planner"], r["robots"])].append(r)
    out: dict = {}
    for scen, by in groups.items():
        out[scen] = {}
        for key, rs in by.items():
            stats = {m: (*mean_ci([r.get(m) for r in rs]), len(rs))
                     for m, _, _ in TABLE_METRICS + tuple(patrol_columns(rs))}
            for m in ("koopman_t90", "sweep_t90"):
                stats[m] = (*mean_ci([r.get(m) for r in rs]), len(rs))
            out[scen][key] = stats
    return out


def format_cell(stat, fmt: str, always_count: bool = False) -> str:
    """A table cell: ``mean ± half`` in ``fmt``, ``(k/n)`` where only k of the n runs have a value, ``–`` for none."""
    mean, half, n, total = stat
    if n == 0:
        return "–"
    txt = fmt.format(mean) + ("" if not math.isfinite(half) else f" ± {fmt.format(half)}")
    return txt + (f" ({n}/{total})" if n < total or always_count else "")


def body_table(rows: list[dict], scenario: str, bodies: list[str]) -> list[str]:
    """The markdown lines of one scenario's side-by-side table: one line per planner (without the
    variant) and team size, per body variant its coverage, t90 and find times (mean ± 95 % interval
    over the ok rows, ``(k/n)`` where only k of n runs reached the event).

    Args:
        rows: the bench rows (with their ``body`` column); scenario: the rows' scenario column;
        bodies: the variants' names, in the suite's order.
    """
    groups: dict = defaultdict(list)
    with_targets = False
    for r in rows:
        if r.get("status") != "ok" or r["scenario"] != scenario or not r.get("body"):
            continue
        suffix = f"[{r['body']}]"
        base = r["planner"][:-len(suffix)] if r["planner"].endswith(suffix) else r["planner"]
        groups[(base, r["robots"], r["body"])].append(r)
        with_targets = with_targets or bool(r.get("n_targets"))
    if not groups:
        return []
    metrics = [m for m in BODY_METRICS if with_targets or not m[0].startswith("t_")]
    head = ["planner", "robots"] + [f"{h} {b}" for b in bodies for _, h, _ in metrics]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for base, robots in sorted({(k[0], k[1]) for k in groups}, key=lambda k: (k[1], k[0])):
        cells = [base, str(robots)]
        for b in bodies:
            rs = groups.get((base, robots, b), [])
            for m, _, f in metrics:
                cells.append(format_cell((*mean_ci([r.get(m) for r in rs]), len(rs)), f) if rs else "–")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def describe_body(body) -> str:
    """A body variant in words: the fields it sets."""
    parts = []
    if body.radius is not None:
        parts.append(f"radius {body.radius:g} m")
    if body.speed is not None:
        parts.append(f"speed {body.speed:g} m/s")
    if body.drive is not None:
        d = body.drive
        parts += [f"{label} {v:g} {unit}" for label, v, unit in (
            ("turn rate <=", d.max_turn_rate, "rad/s"), ("speed <=", d.max_speed, "m/s"),
            ("wheel base", d.wheel_base, "m"), ("wheel speed <=", d.max_wheel_speed, "m/s")) if v is not None]
    if body.detection_probability is not None:
        parts.append(f"detection probability {body.detection_probability:g}")
    if body.report_noise is not None:
        parts.append(f"report noise {body.report_noise:g} m")
    if getattr(body, "odometry_noise", None) is not None:
        parts.append(f"odometry drift {body.odometry_noise:g} m/m")
    if body.collisions is not None:
        parts.append(f"collisions {body.collisions}")
    return ", ".join(parts) if parts else "the scenario's own robots"


def write_report(out: Path, rows: list[dict], jobs, suites, figures: bool = True) -> Path:
    """Write ``out/report.md``, the figures (when matplotlib is there) and ``out/report.html`` (the same
    numbers, sortable and filterable, the figures inline and links to the replay pages that
    :func:`~swarmsearch.bench.replays.find_replays` finds in ``out``: :mod:`.report_html`); return the
    path of ``report.md``."""
    summary = summarise(rows)
    figs: dict = {}
    if figures:
        try:
            from .plots import make_figures
        except ImportError:  # pragma: no cover - matplotlib is in the plot extra
            figs = {}
        else:
            figs = make_figures(out, rows)
    n_failed = sum(r.get("status") != "ok" for r in rows)
    lines = ["# Benchmark report", ""]
    for s in suites:
        lines += [f"Suite **{s.name}**" + (f": {s.description.strip()}" if s.description else ""), ""]
    durations = sorted({j.duration for j in jobs})
    lines += [f"{len(rows)} of {len(jobs)} runs recorded ({n_failed} failed); simulated "
              f"{', '.join(f'{d:g}' for d in durations)} s per run. Cells: mean ± 95 % interval over the "
              "seeds; `(k/n)`: only k of the n runs reached that event. Reference times to 90 % coverage: "
              "Koopman's random search `A ln10 / (N W v)` and the sweep `0.9 A / (N W v)`, W = 2 r.", ""]
    variants = list({j.body.name: j.body for j in jobs if getattr(j, "body", None) is not None}.values())
    bodies = [b.name for b in variants]
    for scen in dict.fromkeys(j.name for j in jobs):
        lines += [f"## {scen}", ""]
        by = summary.get(scen, {})
        if not by:
            lines += ["No finished run.", ""]
            continue
        head = ["planner", "robots"] + [h for _, h, _ in TABLE_METRICS] + ["Koopman t90 [s]", "sweep t90 [s]"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for (planner, robots), st in sorted(by.items(), key=lambda kv: (kv[0][1], kv[0][0])):
            cells = [planner, str(robots)] + [format_cell(st[m], f) for m, _, f in TABLE_METRICS]
            cells += [f"{st['koopman_t90'][0]:.1f}", f"{st['sweep_t90'][0]:.1f}"]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        patrol = patrol_columns([r for r in rows if r.get("scenario") == scen and r.get("status") == "ok"])
        if patrol:
            head = ["planner", "robots"] + [h for _, h, _ in patrol]
            lines += [f"### {scen}: patrol", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
            for (planner, robots), st in sorted(by.items(), key=lambda kv: (kv[0][1], kv[0][0])):
                lines.append("| " + " | ".join([planner, str(robots)] + [format_cell(st[m], f) if m in st else "–"
                                                                         for m, _, f in patrol]) + " |")
            lines.append("")
        if bodies:
            table = body_table(rows, scen, bodies)
            if table:
                lines += [f"### {scen}: body variants side by side", "",
                          "Each planner with every body variant of the suite (" +
                          "; ".join(f"`{b.name}`: {describe_body(b)}" for b in variants) + ").", ""] + table + [""]
        for title, path in figs.get(scen, []):
            lines += [f"![{title}]({path})", ""]
    failed = [r for r in rows if r.get("status") != "ok"]
    if failed:
        lines += ["## Failed runs", "", "| scenario | planner | robots | seed | error |", "|---|---|---|---|---|"]
        for r in failed:
            err = str(r.get("error", "")).replace("|", "\\|")
            lines.append(f"| {r['scenario']} | {r['planner']} | {r['robots']} | {r['seed']} | {err} |")
        lines.append("")
    again = [r for r in rows if int(r.get("attempts") or 1) > 1]
    if again:
        lines += ["## Runs started again", "",
                  f"{len(again)} run(s) lost a worker (killed or crashed) and were started again; the table "
                  "counts each once, from the attempt that finished.", "",
                  "| scenario | planner | robots | seed | attempts | status |", "|---|---|---|---|---|---|"]
        for r in again:
            lines.append(f"| {r['scenario']} | {r['planner']} | {r['robots']} | {r['seed']} | {r['attempts']} "
                         f"| {r.get('status')} |")
        lines.append("")
    path = Path(out) / "report.md"
    atomic_write(path, "\n".join(lines))
    from .replays import find_replays
    from .report_html import write_report_html

    write_report_html(out, rows, jobs, suites, summary, figs, find_replays(out, rows))
    return path
