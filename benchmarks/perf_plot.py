"""Plot cost per robot-step against robots, envs and arena edges from ``perf_scaling.py`` JSON.

Usage::

    python benchmarks/perf_scaling.py --out scaling.json
    python benchmarks/perf_plot.py scaling.json docs/figures/perf_scaling.png
"""

from __future__ import annotations

import json
import sys


def main(src: str, dst: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(src) as f:
        data = json.load(f)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    for ax, key, label in zip(axes, ("robots", "envs", "edges"),
                              ("robots in one env (comms 2 m, 400 m square)", "envs of 64 robots (20 m square)",
                               "arena edges (1,000 robots)")):
        rows = data[key]
        x = [row[key] for row in rows]
        y = [1e9 * row["s_per_robot_step"] for row in rows]
        ax.plot(x, y, "o-")
        ax.set_xscale("log")
        ax.set_ylim(0, 1.15 * max(y))  # from zero: the growth reads as it is
        ax.set_xlabel(label)
        ax.set_ylabel("ns per robot-step")
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"Simulator.step cost, {data['machine']['cpu']} ({data['machine']['cores']} cores), compiled step")
    fig.savefig(dst, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
