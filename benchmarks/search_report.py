"""The chaotic-search results report: T90 against Koopman, time to all targets, redundancy and
unpredictability per planner, team size and arena, from the results.json of bench runs.

    python benchmarks/search_report.py docs/results/search-solo docs/results/search-team \
        docs/results/search-sharing --out docs/results/search

writes ``report.md`` and ``tradeoff.png`` (coverage speed, Koopman T90 / T90, against the entropy rate of
the coarse-grained cell sequence) into ``--out``. A configuration whose runs did not all reach 90 %
is reported with the count that did; its median T90 counts the others as not reached (``>`` the run).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from collections import defaultdict
from pathlib import Path


def _f(v) -> float:
    return float(v) if v not in ("", None) else math.nan


def load(dirs: list[Path]) -> list[dict]:
    """The ok runs of ``results.json`` of each bench directory (with their duration and target count)."""
    rows = []
    for d in dirs:
        for r in json.loads((Path(d) / "results.json").read_text())["runs"]:
            if r["status"] == "ok":
                r = {k: ("" if v is None else v) for k, v in r.items() if k not in ("curve", "curve_t")}
                r["source"] = Path(d).name
                rows.append(r)
    return rows


def median_reached(values: list[float], horizon: float) -> tuple[float, int]:
    """Median with not-reached runs counted as beyond the horizon (inf); and how many reached."""
    reached = [v for v in values if math.isfinite(v)]
    filled = sorted(v if math.isfinite(v) else math.inf for v in values)
    med = statistics.median(filled) if filled else math.nan
    return med, len(reached)


def summarise(rows: list[dict]) -> dict:
    groups: dict = defaultdict(list)
    for r in rows:
        groups[(r["scenario"], int(r["robots"]), r["planner"], r["source"])].append(r)
    out = {}
    for key, rs in groups.items():
        horizon = max(float(r["duration"]) for r in rs)
        t90, n90 = median_reached([_f(r["t90"]) for r in rs], horizon)
        tall, nall = median_reached([_f(r["t_all_targets"]) for r in rs], horizon)
        koop = _f(rs[0]["koopman_t90"])
        out[key] = {
            "n": len(rs), "t90": t90, "n90": n90, "ratio": t90 / koop if math.isfinite(t90) else math.nan, "koopman": koop,
            "t_all": tall, "n_all": nall, "targets": any(int(r["n_targets"] or 0) > 0 for r in rs),
            "redundancy": statistics.mean(_f(r["redundancy"]) for r in rs),
            "entropy": statistics.mean(_f(r["entropy_rate"]) for r in rs),
            "coverage": statistics.mean(_f(r["coverage"]) for r in rs), "horizon": horizon,
        }
    return out


def _t(v: float, n: int, total: int, horizon: float) -> str:
    if not math.isfinite(v):  # the median run never got there
        return f"> {horizon:.0f}" + (f" ({n}/{total})" if n else "")
    s = f"{v:.0f}"
    return s if n == total else f"{s} ({n}/{total})"


def write(summary: dict, out: Path, command: str) -> None:
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# Chaotic search results", "", f"Made by `{command}` from the bench results named there.", "",
             "T90: median time to 90 % coverage over the seeds (a run that never reached it counts as beyond "
             "the horizon; `(k/n)`: k of n runs reached it); ratio: T90 / Koopman's T90 for that team "
             "(< 1 is faster than random search); all targets: median time to find every target; "
             "redundancy: mean visits per covered cell; H: entropy rate of the coarse-grained cell "
             "sequence [bits per transition] (higher is less predictable).", ""]
    for scenario in sorted({k[0] for k in summary}):
        lines += [f"## {scenario}", ""]
        for source in sorted({k[3] for k in summary if k[0] == scenario}):
            keys = sorted((k for k in summary if k[0] == scenario and k[3] == source), key=lambda k: (k[1], k[2]))
            lines += [f"### {source}", "", "| robots | planner | T90 [s] | ratio to Koopman | all targets [s] | "
                      "redundancy | H [bits] | coverage |", "|---|---|---|---|---|---|---|---|"]
            for k in keys:
                s = summary[k]
                ratio = f"{s['ratio']:.2f}" if math.isfinite(s["ratio"]) else "—"
                tall = _t(s["t_all"], s["n_all"], s["n"], s["horizon"]) if s["targets"] else "—"
                lines.append(f"| {k[1]} | {k[2]} | {_t(s['t90'], s['n90'], s['n'], s['horizon'])} | {ratio} | {tall} | "
                             f"{s['redundancy']:.2f} | {s['entropy']:.2f} | {s['coverage']:.3f} |")
            lines.append("")
    lines += ["## Coverage speed against unpredictability", "", "![trade-off](tradeoff.png)", "",
              "Each point is one planner at one team size in one arena: Koopman's T90 divided by the "
              "planner's T90 (higher is faster) against the entropy rate H (higher is less predictable).", ""]
    (out / "report.md").write_text("\n".join(lines))
    _plot(summary, out / "tradeoff.png")


def _plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=90)
    planners = sorted({k[2] for k in summary})
    markers = {"open-square": "o", "cluttered": "s", "office": "^"}
    colours = plt.cm.tab10.colors
    for i, p in enumerate(planners):
        for k, s in summary.items():
            if k[2] != p or not math.isfinite(s["ratio"]) or s["ratio"] <= 0:
                continue
            ax.scatter(s["entropy"], 1.0 / s["ratio"], marker=markers.get(k[0], "x"), color=colours[i % 10],
                       label=p if k == min(kk for kk in summary if kk[2] == p) else None, alpha=0.8)
    ax.axhline(1.0, color="0.5", ls=":", lw=1)
    ax.set_xlabel("entropy rate H [bits per transition]  (unpredictability)")
    ax.set_ylabel("Koopman T90 / T90  (coverage speed)")
    ax.set_title("markers: o open square, s cluttered, ^ office; dotted: random search", fontsize=8)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+", type=Path, help="bench output directories (with results.csv)")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    command = "python benchmarks/search_report.py " + " ".join(str(d) for d in args.dirs) + f" --out {args.out}"
    write(summarise(load(args.dirs)), args.out, command)
    print(f"wrote {args.out / 'report.md'} and {args.out / 'tradeoff.png'}")


if __name__ == "__main__":
    main()
