"""Turning statistics of chaotic robots against the oscillator time scale.

For each oscillator (state-mode heading from its default component, gain 1) and time scale, one
robot runs on the free plane; from its heading series we measure

* the median turning rate |dθ/dt| and the curvature radius v / median|dθ/dt| [m];
* the mean run length between large turns: distance travelled while the heading stays within
  ±π/2 of its value at the start of the run [m].

These set how a chaotic robot searches: a curvature radius far below the sensor width makes it
circle on the spot (the paper's settings), one far above the arena makes it a billiard.

    python benchmarks/turning_stats.py --out docs/figures/turning.png --json docs/figures/turning.json
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from swarmsearch.dynamics import oscillators as osc
from swarmsearch.dynamics.integrate import RK4, integrate
from swarmsearch.dynamics.heading import HeadingMap


def run_lengths(theta: np.ndarray, step: float) -> float:
    """Mean distance between large turns (|θ − θ_run_start| > π/2)."""
    lengths, start, ref = [], 0, theta[0]
    for k in range(1, theta.size):
        if abs(theta[k] - ref) > np.pi / 2:
            lengths.append((k - start) * step)
            start, ref = k, theta[k]
    return float(np.mean(lengths)) if lengths else float(theta.size * step)


def stats(name: str, time_scale: float, t_total: float = 400.0, dt: float = 0.01, speed: float = 1.0) -> dict:
    system = osc.make(name)
    hmap = HeadingMap.for_system(system)
    x0 = np.asarray(system.initial, float)
    n = int(t_total / dt)
    traj = integrate(system.deriv, x0, dt * time_scale, n, RK4, system_name=name)
    theta = hmap.raw(traj)
    rate = np.abs(np.diff(theta)) / dt
    med = float(np.median(rate))
    return {"oscillator": name, "time_scale": time_scale, "median_turn_rate": med,
            "curvature_radius": speed / med if med > 0 else float("inf"),
            "run_length": run_lengths(theta, speed * dt)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="PNG plot")
    ap.add_argument("--json", default=None, help="JSON table")
    ap.add_argument("--t-total", type=float, default=400.0)
    args = ap.parse_args()
    scales = [1.0, 0.3, 0.1, 0.03, 0.01, 0.003]
    rows = [stats(name, ts, args.t_total) for name in ("lorenz", "arnold", "chua", "rossler") for ts in scales]
    text = json.dumps(rows, indent=1)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text + "\n")
    if args.out:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), dpi=90)
        for name in dict.fromkeys(r["oscillator"] for r in rows):
            rs = [r for r in rows if r["oscillator"] == name]
            axes[0].loglog([r["time_scale"] for r in rs], [r["curvature_radius"] for r in rs], "o-", label=name)
            axes[1].loglog([r["time_scale"] for r in rs], [r["run_length"] for r in rs], "o-", label=name)
        for ax, label in zip(axes, ("curvature radius v/|dθ/dt| [m]", "run length between large turns [m]")):
            ax.axhline(0.5, color="0.5", ls=":", lw=1)
            ax.axhline(20.0, color="0.5", ls="--", lw=1)
            ax.set_xlabel("oscillator time scale")
            ax.set_ylabel(label)
        axes[0].legend(fontsize=8)
        axes[0].set_title("dotted: sensor width 0.5 m; dashed: 20 m arena", fontsize=8)
        fig.tight_layout()
        fig.savefig(args.out)


if __name__ == "__main__":
    main()
