"""The chaotic-search results report: T90 against Koopman, time to all targets, redundancy at 90 %
coverage and unpredictability per planner, team size and arena, from the results.json of bench runs.

    python benchmarks/search_report.py docs/results/search-solo docs/results/search-team \
        docs/results/search-sharing --out docs/results/search
    python benchmarks/search_report.py docs/results/search-scale --out docs/results/scale \
        --strategies lorenz-swarm

writes ``report.md``, ``tradeoff.png`` (coverage speed, Koopman T90 / T90, against the entropy rate of
the coarse-grained cell sequence, one panel per team size), ``scaling.png`` (the T90 ratio to Koopman
against the team size, one panel per arena) and ``targets.png`` (the time to all targets against the team
size, with the fastest and slowest run) into ``--out``. A configuration whose runs did not all
reach 90 % is reported with the count that did; its median T90 counts the others as not reached (``>``
the run). With ``--strategies``, a last section checks the targets of the team strategies: T90 <= 0.7x
Koopman at every team size (open square and cluttered arena), entropy rate >= 1 bit, all targets found
sooner than billiard and random walk at every size, redundancy at 90 % coverage growing less than linearly
with the team (the slope of log redundancy against log team size below 1).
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
        talls = [_f(r["t_all_targets"]) for r in rs]
        tall, nall = median_reached(talls, horizon)
        koop = _f(rs[0]["koopman_t90"])
        red90 = [_f(r.get("redundancy_90")) for r in rs]
        red90 = [v for v in red90 if math.isfinite(v)]
        out[key] = {
            "red90": statistics.median(red90) if red90 else math.nan, "n_red90": len(red90),
            "n": len(rs), "t90": t90, "n90": n90, "ratio": t90 / koop if math.isfinite(t90) else math.nan, "koopman": koop,
            "t_all": tall, "n_all": nall, "targets": any(int(r["n_targets"] or 0) > 0 for r in rs),
            "t_all_range": _spread(talls),
            "redundancy": statistics.mean(_f(r["redundancy"]) for r in rs),
            "entropy": statistics.mean(_f(r["entropy_rate"]) for r in rs),
            "coverage": statistics.mean(_f(r["coverage"]) for r in rs), "horizon": horizon,
        }
    return out


def _spread(values: list[float]) -> tuple[float, float]:
    """Lowest and highest value (a run that never got there: inf)."""
    filled = [v if math.isfinite(v) else math.inf for v in values]
    return (min(filled), max(filled)) if filled else (math.nan, math.nan)


def _range(lo: float, hi: float, horizon: float) -> str:
    def one(v: float) -> str:
        return f"> {horizon:.0f}" if not math.isfinite(v) else f"{v:.0f}"
    return f"{one(lo)}–{one(hi)}"


def _t(v: float, n: int, total: int, horizon: float) -> str:
    if not math.isfinite(v):  # the median run never got there
        return f"> {horizon:.0f}" + (f" ({n}/{total})" if n else "")
    s = f"{v:.0f}"
    return s if n == total else f"{s} ({n}/{total})"


def write(summary: dict, out: Path, command: str, strategies: list[str] | None = None) -> None:
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# Chaotic search results", "", f"Made by `{command}` from the bench results named there.", "",
             "T90: median time to 90 % coverage over the seeds (a run that never reached it counts as beyond "
             "the horizon; `(k/n)`: k of n runs reached it); ratio: T90 / Koopman's T90 for that team "
             "(< 1 is faster than random search); all targets: median time to find every target; "
             "redundancy: mean visits per covered cell at the end of the run; at 90 %: the same when the "
             "team first covered 90 % (median of the runs that did; teams compared at equal coverage); "
             "range: the fastest and the slowest run's time to all targets; "
             "H: entropy rate of the coarse-grained cell "
             "sequence [bits per transition] (higher is less predictable).", ""]
    for scenario in sorted({k[0] for k in summary}):
        lines += [f"## {scenario}", ""]
        for source in sorted({k[3] for k in summary if k[0] == scenario}):
            keys = sorted((k for k in summary if k[0] == scenario and k[3] == source), key=lambda k: (k[1], k[2]))
            lines += [f"### {source}", "", "| robots | planner | T90 [s] | ratio to Koopman | all targets [s] | range [s] | "
                      "redundancy at 90 % | redundancy | H [bits] | coverage |", "|---|---|---|---|---|---|---|---|---|---|"]
            for k in keys:
                s = summary[k]
                ratio = f"{s['ratio']:.2f}" if math.isfinite(s["ratio"]) else "—"
                tall = _t(s["t_all"], s["n_all"], s["n"], s["horizon"]) if s["targets"] else "—"
                spread = _range(*s["t_all_range"], s["horizon"]) if s["targets"] else "—"
                red90 = "—" if not math.isfinite(s["red90"]) else (
                    f"{s['red90']:.2f}" + ("" if s["n_red90"] == s["n"] else f" ({s['n_red90']}/{s['n']})"))
                lines.append(f"| {k[1]} | {k[2]} | {_t(s['t90'], s['n90'], s['n'], s['horizon'])} | {ratio} | {tall} | {spread} | "
                             f"{red90} | {s['redundancy']:.2f} | {s['entropy']:.2f} | {s['coverage']:.3f} |")
            lines.append("")
    lines += ["## Coverage speed against unpredictability", "", "![trade-off](tradeoff.png)", "",
              "Each point is one planner in one arena, one panel per team size: Koopman's T90 divided by the "
              "planner's T90 (higher is faster) against the entropy rate H (higher is less predictable).", "",
              "## T90 against the team size", "", "![scaling](scaling.png)", "",
              "T90 / Koopman's T90 for the same team (lower is faster; dotted: random search, dashed: 0.7), one "
              "panel per arena; a configuration whose median run did not reach 90 % is left out.", "",
              "## Time to all targets against the team size", "", "![targets](targets.png)", "",
              "Median time to find every target (bars: the fastest and the slowest run; an open marker: the median "
              "run did not find them all, drawn at the horizon), one panel per arena with targets.", ""]
    if strategies:
        lines += targets(summary, strategies)
    (out / "report.md").write_text("\n".join(lines))
    _plot(summary, out / "tradeoff.png")
    _plot_scaling(summary, out / "scaling.png")
    _plot_targets(summary, out / "targets.png")


def _slope(sizes: list[int], values: list[float]) -> float:
    """Least-squares slope of log(value) against log(size)."""
    x, y = [math.log(s) for s in sizes], [math.log(v) for v in values]
    mx, my = statistics.mean(x), statistics.mean(y)
    return sum((a - mx) * (b - my) for a, b in zip(x, y)) / sum((a - mx) ** 2 for a in x)


def targets(summary: dict, strategies: list[str]) -> list[str]:
    """The targets section: for each strategy and arena, which of the targets hold (computed, not typed)."""
    lines = ["## Targets", "",
             "Computed from the tables above (medians over the seeds). T90: T90 <= 0.7x Koopman at every team "
             "size (the target is set for the open square and the cluttered arena; the office is shown too); "
             "H: the lowest entropy rate over the sizes (target >= 1.0 bit); all targets: found sooner than by "
             "both billiard and random walk at every size (a run that did not find them all counts as beyond "
             "the horizon); margin: the largest ratio over the sizes of the strategy's median time to all targets "
             "to the faster of billiard's and random walk's (< 1: sooner at every size); redundancy: slope of "
             "log(redundancy at 90 %) against log(team size) (target < 1, sub-linear).", "",
             "| arena | strategy | worst T90 ratio (size) | T90 <= 0.7x | min H [bits] | all targets sooner | "
             "margin (size) | redundancy slope |", "|---|---|---|---|---|---|---|---|"]
    for scenario, source in sorted({(k[0], k[3]) for k in summary}):
        for p in strategies:
            keys = sorted((k for k in summary if k[0] == scenario and k[3] == source and k[2] == p),
                          key=lambda k: k[1])
            if not keys:
                continue
            ratios = [(summary[k]["ratio"] if math.isfinite(summary[k]["ratio"]) else math.inf, k[1]) for k in keys]
            worst = max(ratios)
            ent = min(summary[k]["entropy"] for k in keys)
            beats, judged, margin = [], False, (-math.inf, 0)
            for k in keys:
                mine = summary[k]
                if not mine["targets"]:
                    continue
                judged = True
                others = [summary.get((k[0], k[1], b, k[3])) for b in ("billiard", "random_walk")]
                if any(o is None for o in others):
                    beats.append(f"{k[1]}: no baseline")
                    continue
                if not all(mine["t_all"] < o["t_all"] for o in others):
                    beats.append(f"not at {k[1]}")
                best = min(o["t_all"] for o in others)
                ratio = (mine["t_all"] / best if math.isfinite(best) else 0.0) if math.isfinite(mine["t_all"]) else math.inf
                margin = max(margin, (ratio, k[1]))
            tall = "—" if not judged else ("yes" if not beats else "no (" + ", ".join(beats) + ")")
            red = [(k[1], summary[k]["red90"]) for k in keys if math.isfinite(summary[k]["red90"])]
            slope = _slope([a for a, _ in red], [b for _, b in red]) if len(red) >= 2 else math.nan
            w = "never" if not math.isfinite(worst[0]) else f"{worst[0]:.2f}"
            sl = "—" if not math.isfinite(slope) else f"{slope:.2f}"
            mg = "—" if not judged or beats and beats[0].endswith("no baseline") else (
                "never" if not math.isfinite(margin[0]) else f"{margin[0]:.2f} ({margin[1]})")
            lines.append(f"| {scenario} ({source}) | {p} | {w} ({worst[1]}) | {'yes' if worst[0] <= 0.7 else 'no'} | "
                         f"{ent:.2f} | {tall} | {mg} | {sl} |")
    lines.append("")
    return lines


def _marker(scenario: str) -> str:
    return "o" if scenario.startswith("open-square") else {"cluttered": "s", "office": "^"}.get(scenario, "x")


def _plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = sorted({k[1] for k in summary})
    cols = min(len(sizes), 3)
    rows = -(-len(sizes) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows + 0.6), dpi=90, squeeze=False,
                             sharex=True, sharey=True)
    planners = sorted({k[2] for k in summary})
    colours = plt.cm.tab10.colors
    labelled: set[str] = set()
    for ax, n in zip(axes.flat, sizes):
        for i, p in enumerate(planners):
            pts = [(k, s) for k, s in summary.items() if k[1] == n and k[2] == p and math.isfinite(s["ratio"])
                   and s["ratio"] > 0]
            for k, s in pts:
                ax.scatter(s["entropy"], 1.0 / s["ratio"], marker=_marker(k[0]), color=colours[i % 10],
                           label=p if p not in labelled else None, alpha=0.8)
                labelled.add(p)
        ax.axhline(1.0, color="0.5", ls=":", lw=1)
        ax.set_title(f"{n} robot{'s' if n > 1 else ''}", fontsize=9)
    for ax in axes.flat[len(sizes):]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("entropy rate H [bits per transition]")
    for ax in axes[:, 0]:
        ax.set_ylabel("Koopman T90 / T90")
    fig.suptitle("coverage speed against unpredictability; markers: o open square, s cluttered, ^ office; "
                 "dotted: random search", fontsize=9)
    fig.legend(fontsize=7, ncol=min(len(planners), 6), loc="lower center")
    fig.tight_layout(rect=(0, 0.06 if len(planners) <= 6 else 0.1, 1, 0.96))
    fig.savefig(path)
    plt.close(fig)


def _team_axis(ax, summary: dict, arena: str) -> None:
    """Log-log axes over the team sizes of ``arena``, labelled by team size."""
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    sizes = sorted({k[1] for k in summary if k[0] == arena})
    ax.set_xticks(sizes, [str(n) for n in sizes])
    ax.minorticks_off()
    ax.set_title(arena, fontsize=9)
    ax.set_xlabel("robots")


def _finish(fig, planners, path: Path) -> None:
    """The planners' legend under the panels, then the figure written to ``path``."""
    import matplotlib.pyplot as plt

    fig.legend(fontsize=7, ncol=min(len(planners), 8), loc="lower center")
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.savefig(path)
    plt.close(fig)


def _plot_scaling(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    arenas = sorted({k[0] for k in summary})
    planners = sorted({k[2] for k in summary})
    fig, axes = plt.subplots(1, len(arenas), figsize=(4.4 * len(arenas), 3.8), dpi=90, squeeze=False, sharey=True)
    colours = plt.cm.tab10.colors
    for ax, a in zip(axes[0], arenas):
        for i, p in enumerate(planners):
            pts = sorted((k[1], s["ratio"]) for k, s in summary.items() if k[0] == a and k[2] == p
                         and math.isfinite(s["ratio"]))
            if pts:
                ax.plot([x for x, _ in pts], [y for _, y in pts], marker="o", ms=3, color=colours[i % 10],
                        label=p if a == arenas[0] else None)
        ax.axhline(1.0, color="0.5", ls=":", lw=1)
        ax.axhline(0.7, color="0.3", ls="--", lw=1)
        _team_axis(ax, summary, a)
        ax.set_yticks([0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0], ["0.3", "0.5", "0.7", "1", "1.5", "2", "3"])
    axes[0, 0].set_ylabel("T90 / Koopman's T90")
    _finish(fig, planners, path)


def _plot_targets(summary: dict, path: Path) -> None:
    """Median time to all targets against the team size, one panel per arena with targets; bars: the
    fastest and the slowest run; a run that did not find them all is drawn at the horizon (open marker)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    arenas = sorted({k[0] for k, s in summary.items() if s["targets"]})
    if not arenas:
        return
    planners = sorted({k[2] for k in summary})
    fig, axes = plt.subplots(1, len(arenas), figsize=(4.4 * len(arenas), 3.8), dpi=90, squeeze=False)
    colours = plt.cm.tab10.colors
    for ax, a in zip(axes[0], arenas):
        for i, p in enumerate(planners):
            keys = sorted((k for k in summary if k[0] == a and k[2] == p), key=lambda k: k[1])
            if not keys:
                continue
            x = [k[1] * 1.06 ** (i - len(planners) / 2) for k in keys]  # planners side by side
            med = [min(summary[k]["t_all"], summary[k]["horizon"]) for k in keys]
            lo = [min(summary[k]["t_all_range"][0], summary[k]["horizon"]) for k in keys]
            hi = [min(summary[k]["t_all_range"][1], summary[k]["horizon"]) for k in keys]
            ax.errorbar(x, med, yerr=[[m - l for m, l in zip(med, lo)], [h - m for m, h in zip(med, hi)]],
                        color=colours[i % 10], marker="o", ms=3, lw=1, capsize=2, label=p if a == arenas[0] else None)
            out = [(xx, m) for xx, m, k in zip(x, med, keys) if not math.isfinite(summary[k]["t_all"])]
            if out:
                ax.scatter([u for u, _ in out], [v for _, v in out], facecolors="white", edgecolors=colours[i % 10],
                           zorder=3, s=22)
        _team_axis(ax, summary, a)
    axes[0, 0].set_ylabel("time to all targets [s]")
    _finish(fig, planners, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+", type=Path, help="bench output directories (with results.csv)")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--strategies", nargs="*", default=[], help="planners whose targets are checked")
    args = ap.parse_args()
    command = "python benchmarks/search_report.py " + " ".join(str(d) for d in args.dirs) + f" --out {args.out}"
    if args.strategies:
        command += " --strategies " + " ".join(args.strategies)
    write(summarise(load(args.dirs)), args.out, command, args.strategies)
    print(f"wrote {args.out / 'report.md'}, {args.out / 'tradeoff.png'}, {args.out / 'scaling.png'} and "
          f"{args.out / 'targets.png'}")


if __name__ == "__main__":
    main()
