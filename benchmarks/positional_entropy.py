"""Position-aware entropy rate of one robot, its runs pooled (open square and cluttered yard of search-scale).

The bench's entropy rate pools transitions over positions (:func:`swarmsearch.bench.metrics.entropy_rate`),
an upper bound where a rule depends on the position; this pools the position-aware plug-in estimate
(:func:`swarmsearch.bench.metrics.positional_entropy_rate`) over RUNS one-robot runs instead, so that its
(cell, entry) contexts are sampled. The runs have the seeds of the search-scale suite's jobs of
``lorenz-swarm`` with one robot (indices 0 .. RUNS-1), whatever the preset::

    python benchmarks/positional_entropy.py lorenz-swarm [--runs 10] [--duration 2000]

Prints, per arena, the position-aware estimate of the pooled runs and the median over the runs of the
pooled estimate of each run alone (the walls of the window only, not the bench's closed coarse cells).
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from swarmsearch.bench import metrics as mx
from swarmsearch.bench.jobs import COARSE_RADII, derive_seed, with_planner, with_robots
from swarmsearch.config.scenario import load_scenario
from swarmsearch.sim.simulator import Simulator

SUITE = pathlib.Path(__file__).resolve().parent / "suites" / "search-scale"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset", help="a preset name or file (the planner of the one robot)")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--duration", type=float, default=2000.0, help="simulated seconds per run")
    args = ap.parse_args()
    for arena in ("open-square", "cluttered"):
        sc = load_scenario(str(SUITE / f"{arena}-targets.toml"), sim__dt=0.05)
        seeds = [derive_seed("search-scale", f"{arena}-targets", "lorenz-swarm", 1, k) for k in range(args.runs)]
        sim = Simulator(with_planner(with_robots(sc, 1), args.preset), n_envs=args.runs, seed=seeds)
        coarse = COARSE_RADII * float(np.mean(sim.sensor_radius))
        shape = mx.coarse_shape(sim.arena.bounds, coarse)
        steps = int(round(args.duration / sim.dt))
        cells = np.empty((steps + 1, args.runs), dtype=np.int64)  # (T, runs): each run one robot's column
        cells[0] = mx.coarse_cells(sim.positions[:, 0], sim.arena.bounds, coarse)
        for k in range(1, steps + 1):
            sim.step()
            cells[k] = mx.coarse_cells(sim.positions[:, 0], sim.arena.bounds, coarse)
        alone = np.median([mx.entropy_rate(cells[:, [r]], shape) for r in range(args.runs)])
        print(f"{arena}: position-aware {mx.positional_entropy_rate(cells):.3f} bits ({args.runs} runs pooled); "
              f"pooled over positions {alone:.3f} (median of the runs)", flush=True)


if __name__ == "__main__":
    main()
