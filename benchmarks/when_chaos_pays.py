"""The tables and the trade-off figure of docs/when-chaos-pays.md, read from the stored bench results.

Each job's results come from one bench command (run them first; each keeps what it finished and
resumes with ``--resume``):

    swarmsearch bench search-team --out docs/results/search-team   # static search (stored)
    swarmsearch bench moving --out docs/results/moving             # moving targets
    swarmsearch bench patrol --out docs/results/patrol             # patrol and intruders
    swarmsearch bench drift --out docs/results/drift               # localisation drift
    python benchmarks/predictability.py                            # the predicting intruder vs dwell

then

    python benchmarks/when_chaos_pays.py [--results docs/results] [--figure docs/figures/chaos-tradeoff.png]

prints every table of the page (mean ± 95 % interval over the seeds) and draws the trade-off between
how long a patrol leaves its points idle and how often it catches an intruder who watched it.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
from collections import defaultdict

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: The motion of each target of scenarios/moving-targets.toml, in order.
MOVING_KINDS = ("random walk", "random walk", "Levy", "evasive")
#: Planners that read the position (the others are chaotic or random and read none).
PLANNED = ("cyclic", "chaotic_tour", "lawnmower")


def rows(results: pathlib.Path, suite: str) -> list[dict]:
    """The finished rows of a suite's ``results.json`` (failed runs left out)."""
    path = results / suite / "results.json"
    if not path.exists():
        raise SystemExit(f"{path}: missing; run `swarmsearch bench {suite} --out {results / suite}` first")
    return [r for r in json.loads(path.read_text())["runs"] if r.get("status") == "ok"]


def stat(values) -> tuple[float, float, int]:
    """Mean, the half-width of its 95 % t interval, and the count of the finite values."""
    from scipy.stats import t

    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if len(v) == 0:
        return math.nan, math.nan, 0
    if len(v) == 1:
        return float(v[0]), math.nan, 1
    return float(v.mean()), float(t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v))), len(v)


def cell(values, fmt: str = ".1f", of: int | None = None) -> str:
    m, h, n = stat(values)
    if n == 0:
        return "–"
    text = f"{m:{fmt}}" + (f" ± {h:{fmt}}" if math.isfinite(h) else "")
    return text + (f" ({n}/{of})" if of is not None and n < of else "")


def by_planner(rs: list[dict], **match) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = defaultdict(list)
    for r in rs:
        if all(r.get(k) == v for k, v in match.items()):
            out[r["planner"]].append(r)
    return dict(sorted(out.items()))


def table(head: list[str], body: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return "\n".join(lines)


def static_table(results: pathlib.Path) -> str:
    groups = by_planner(rows(results, "search-team"), scenario="cluttered", robots=4)
    body = [[p, cell([r["t90"] for r in g], ".0f", len(g)), cell([r["targets_found"] for r in g], ".2f"),
             cell([r["t_all_targets"] for r in g], ".0f", len(g)), cell([r["entropy_rate"] for r in g], ".2f")]
            for p, g in groups.items()]
    return table(["planner", "t90 [s]", "targets found (of 2)", "all found [s]", "entropy rate [bit]"], body)


def moving_table(results: pathlib.Path) -> str:
    groups = by_planner(rows(results, "moving"))
    body = []
    for p, g in groups.items():
        when = np.array([[np.nan if t["found"] is None else t["found"] for t in r["target_events"]] for r in g])
        first = [r["t_first_target"] for r in g]
        kinds = {}
        for k in dict.fromkeys(MOVING_KINDS):
            cols = when[:, [i for i, m in enumerate(MOVING_KINDS) if m == k]]
            hit = np.isfinite(cols)
            kinds[k] = f"{hit.mean():.2f} / " + (f"{np.nanmean(cols):.0f} s" if hit.any() else "–")
        body.append([p, cell([r["targets_found"] for r in g], ".2f"), cell(first, ".0f", len(g)),
                     *[kinds[k] for k in kinds],
                     cell([r.get("koopman_moving_find") for r in g], ".0f"),
                     cell([r.get("relative_speed") for r in g], ".2f")])
    kinds = list(dict.fromkeys(MOVING_KINDS))
    return table(["planner", "found (of 4)", "first find [s]", *[f"{k}: found / mean find time" for k in kinds],
                  "Koopman find, moving [s]", "E|v_r - v_t| [m/s]"], body)


def patrol_rows(results: pathlib.Path, suite: str = "patrol") -> dict[str, list[dict]]:
    return by_planner(rows(results, suite))


def patrol_table(groups: dict[str, list[dict]]) -> str:
    cyc = stat([r["idleness_mean"] for r in groups.get("cyclic", [])])[0]
    body = [[p, cell([r["idleness_mean"] for r in g]), f"{stat([r['idleness_mean'] for r in g])[0] / cyc:.2f}",
             cell([r["idleness_worst"] for r in g], ".0f"), cell([r["interval_cv"] for r in g], ".2f"),
             cell([r["entropy_rate"] for r in g], ".2f")] for p, g in groups.items()]
    return table(["planner", "mean idleness [s]", "x cyclic", "worst idleness [s]", "interval CV",
                  "entropy rate [bit]"], body)


def intruder_table(groups: dict[str, list[dict]]) -> str:
    body = [[p, *[cell([r.get(f"detect_{s}") for r in g], ".2f") for s in ("random", "watching", "predicting")]]
            for p, g in groups.items()]
    return table(["planner", "random", "watching", "predicting (1e-3)"], body)


def predictability_table(results: pathlib.Path) -> str:
    path = results / "predictability.json"
    if not path.exists():
        raise SystemExit(f"{path}: missing; run `python benchmarks/predictability.py` first")
    d = json.loads(path.read_text())
    dwells = d["rows"][0]["dwells"]
    body = []
    for c in d["rows"]:
        horizon = c.get("lyapunov_horizon")
        body.append([c["planner"], f"{c['precision']:g}", *[f"{s:.2f}" for s in c["success"]],
                     f"{horizon:.1f}" if horizon else "–",
                     f"{c['measured_horizon']:.1f}" if c.get("measured_horizon") else "–",
                     f"{c['half_success_dwell']:.1f}" if c.get("half_success_dwell") else "–"])
    return table(["planner", "precision", *[f"{w:g} s" for w in dwells], "Lyapunov horizon [s]",
                  "measured horizon [s]", "half-success dwell [s]"], body)


def drift_table(results: pathlib.Path) -> str:
    rs = rows(results, "drift")
    out = defaultdict(list)
    for r in rs:
        out[(r["planner"].split("[")[0], r.get("body") or "")].append(r)
    bodies = sorted({b for _, b in out}, key=lambda b: (b != "exact", b))
    body = []
    for p in sorted({p for p, _ in out}):
        line = [p]
        for b in bodies:
            g = out.get((p, b), [])
            line.append(cell([r["idleness_mean"] for r in g]) + " / " + cell([r.get("detect_watching") for r in g], ".2f"))
        body.append(line)
    return table(["planner", *[f"{b}: idleness [s] / watching" for b in bodies]], body)


def tradeoff_figure(groups: dict[str, list[dict]], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax, key, label in ((axes[0], "detect_watching", "detection of a watching intruder (dwell 15 s)"),
                           (axes[1], "entropy_rate", "entropy rate of the route [bit / step]")):
        for p, g in groups.items():
            xs = np.array([r["idleness_mean"] for r in g], dtype=float)
            ys = np.array([np.nan if r.get(key) is None else r[key] for r in g], dtype=float)
            x, y = float(np.mean(xs)), float(np.nanmean(ys))
            colour = "tab:red" if p in PLANNED else ("tab:blue" if p in ("billiard", "random_walk", "levy") else "tab:green")
            # bars: the range over the seeds (3 seeds: an interval would be wider than the axes)
            ax.errorbar(x, y, xerr=[[x - xs.min()], [xs.max() - x]], yerr=[[y - np.nanmin(ys)], [np.nanmax(ys) - y]],
                        fmt="o", color=colour, ms=5, capsize=2, lw=0.8)
            ax.annotate(p, (x, y), textcoords="offset points", xytext=(4, 3), fontsize=6.5)
        ax.set_xscale("log")
        ax.set_xlabel("mean idleness of the points [s] (log)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(0.0, 1.0)
    axes[0].set_title("routes planned on positions (red), random walks (blue), free chaos (green);\n"
                      "means over 3 seeds, bars their range", fontsize=8.5)
    fig.suptitle("patrol-yard, 2 robots, 1500 s: idleness against unpredictability", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=pathlib.Path, default=ROOT / "docs" / "results")
    ap.add_argument("--figure", type=pathlib.Path, default=ROOT / "docs" / "figures" / "chaos-tradeoff.png")
    args = ap.parse_args(argv)
    sections = [("Static search (cluttered yard, 4 robots, 1000 s)", lambda: static_table(args.results)),
                ("Moving targets (moving-targets, 4 robots, 600 s)", lambda: moving_table(args.results))]
    groups = patrol_rows(args.results)
    sections += [("Patrol (patrol-yard, 2 robots, 1500 s)", lambda: patrol_table(groups)),
                 ("Intruders, dwell 15 s: detection probability", lambda: intruder_table(groups)),
                 ("Predicting intruder: success against dwell", lambda: predictability_table(args.results)),
                 ("Drift (patrol-yard)", lambda: drift_table(args.results))]
    for title, make in sections:
        print(f"### {title}\n\n{make()}\n")
    tradeoff_figure(groups, args.figure)
    print(f"wrote {args.figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
