"""Benchmark figures (matplotlib, Agg): per scenario, coverage curves with the reference curves,
time to 90 % coverage and targets found by planner and team size, and visit heatmaps."""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path

import numpy as np

__all__ = ["make_figures"]


def _save(fig, path: Path) -> None:
    """``fig`` to ``path`` through a temporary file and ``os.replace`` (:func:`swarmsearch.files.replacing`):
    a failed write (a full disk) leaves neither a truncated figure nor the temporary file."""
    from ..files import replacing

    with replacing(path) as tmp:
        fig.savefig(tmp, dpi=80)


def _finish(fig, title: str, fontsize: int, path: Path) -> str:
    """Give ``fig`` its title, lay it out, save it to ``path`` and close it; returns the path the report
    links, ``figures/<name>``."""
    import matplotlib.pyplot as plt

    fig.suptitle(title, fontsize=fontsize)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return f"figures/{path.name}"


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def make_figures(out: Path, rows: list[dict]) -> dict[str, list[tuple[str, str]]]:
    """Write the figures under ``out/figures`` and return ``{scenario: [(title, relative path)]}``."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig_dir = Path(out) / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    ok = [r for r in rows if r.get("status") == "ok" and r.get("curve")]
    by_scen: dict = defaultdict(list)
    for r in ok:
        by_scen[r["scenario"]].append(r)
    made: dict = {}
    for scen, rs in by_scen.items():
        made[scen] = []
        planners = list(dict.fromkeys(r["planner"] for r in rs))
        teams = sorted({r["robots"] for r in rs})
        colours = {p: plt.cm.tab10(i % 10) for i, p in enumerate(planners)}
        slug = _slug(scen)

        fig, axes = plt.subplots(1, len(teams), figsize=(4.2 * len(teams), 3.4), squeeze=False, sharey=True)
        for ax, n in zip(axes[0], teams):
            sub = [r for r in rs if r["robots"] == n]
            for p in planners:
                cur = [r for r in sub if r["planner"] == p]
                if not cur:
                    continue
                t = np.asarray(cur[0]["curve_t"])
                c = np.mean([r["curve"] for r in cur if len(r["curve"]) == len(t)], axis=0)
                ax.plot(t, c, color=colours[p], label=p, lw=1.3)
            r0 = sub[0]
            t = np.asarray(r0["curve_t"])
            x = r0["rate"] * t / r0["area"]
            ax.plot(t, 1 - np.exp(-x), "k--", lw=1, label="Koopman")
            ax.plot(t, np.minimum(1, x), "k:", lw=1, label="sweep")
            ax.set_title(f"{n} robot{'s' if n > 1 else ''}")
            ax.set_xlabel("t [s]")
            ax.set_ylim(0, 1.02)
        axes[0][0].set_ylabel("coverage C(t)")
        axes[0][-1].legend(fontsize=7, loc="lower right")
        made[scen].append(("coverage curves", _finish(fig, scen, 10, fig_dir / f"{slug}-coverage.png")))

        metrics = [("t90", "time to 90 % coverage [s]")]
        if any(r.get("n_targets") for r in rs):
            metrics.append(("targets_found", "targets found"))
        fig, axes = plt.subplots(1, len(metrics), figsize=(5.0 * len(metrics), 3.4), squeeze=False)
        for ax, (m, label) in zip(axes[0], metrics):
            width = 0.8 / max(1, len(planners))
            for i, p in enumerate(planners):
                means = []
                for n in teams:
                    vals = [r[m] for r in rs if r["planner"] == p and r["robots"] == n and r.get(m) is not None]
                    means.append(np.mean(vals) if vals else np.nan)
                ax.bar(np.arange(len(teams)) + (i - (len(planners) - 1) / 2) * width, means, width,
                       color=colours[p], label=p)
            if m == "t90":
                for n_i, n in enumerate(teams):
                    r0 = next(r for r in rs if r["robots"] == n)
                    ax.plot([n_i - 0.45, n_i + 0.45], [r0["koopman_t90"]] * 2, "k--", lw=1)
                    ax.plot([n_i - 0.45, n_i + 0.45], [r0["sweep_t90"]] * 2, "k:", lw=1)
            ax.set_xticks(np.arange(len(teams)), [str(n) for n in teams])
            ax.set_xlabel("robots")
            ax.set_ylabel(label)
        axes[0][0].legend(fontsize=7)
        made[scen].append(("time to 90 % and targets by planner and team size",
                           _finish(fig, f"{scen} (missing bar: not reached; dashed Koopman, dotted sweep)", 9,
                                   fig_dir / f"{slug}-by-team.png")))

        heat = [r for r in rs if r.get("visits") is not None and r["robots"] == teams[-1]]
        heat = list({r["planner"]: r for r in sorted(heat, key=lambda r: -r["seed"])}.values())
        if heat:
            cols = min(5, len(heat))
            rws = int(np.ceil(len(heat) / cols))
            fig, axes = plt.subplots(rws, cols, figsize=(2.6 * cols, 2.6 * rws), squeeze=False)
            for ax in axes.ravel():
                ax.axis("off")
            for ax, r in zip(axes.ravel(), heat):
                v = np.asarray(r["visits"], float)
                free = np.asarray(r["free"], bool)
                img = np.where(free, np.log10(1 + v), np.nan)
                x0, y0, x1, y1 = r["bounds"]
                ax.imshow(img, origin="lower", extent=(x0, x1, y0, y1), cmap="viridis")
                ax.set_title(f"{r['planner']} (seed {r['seed']})", fontsize=8)
            made[scen].append(("visit heatmaps", _finish(fig, f"{scen}: log10(1 + visits), {teams[-1]} robot(s)", 9,
                                                         fig_dir / f"{slug}-visits.png")))
    return made
