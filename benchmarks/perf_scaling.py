"""Targets 3 and 4: cost per robot-step against robots (comms on), envs, and arena edges.

* robots: one env, 256 .. 16,384 Lorenz robots in a 400 m square, communication range 2 m, coverage
  on (cells of 2 m); cost per robot-step and the memory the simulator allocates (tracemalloc peak
  of a step and the size of its state arrays), which must grow linearly;
* envs: 1 .. 256 envs of 64 robots in the 20 m square, no communication;
* edges: 1,000 robots in a 40 m square with 0 .. 124 small square obstacles (4 .. 500 edges).

The sweep goes past the default limit of 10,000 robots per scenario (``SWARMSEARCH_MAX_ROBOTS``,
``docs/scenario-format.md``, "Limits"), so this script raises that limit for itself to the largest
team it builds (unless it is set already).

Usage: ``python benchmarks/perf_scaling.py [--quick] [--out results.json]``; prints JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tracemalloc

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
os.environ.setdefault("SWARMSEARCH_MAX_ROBOTS", "16384")  # the sweep's largest team

import numpy as np  # noqa: E402
import perf_common as pc  # noqa: E402

import swarmsearch as ss  # noqa: E402


def _cost(sim: ss.Simulator, steps: int) -> float:
    """Seconds per robot-step (best of 3)."""
    sim.step(2)
    rate = pc.best_rate(lambda: sim.step(steps), steps * sim.n_envs * sim.n_robots, repeats=3, min_time=0.2)
    return 1.0 / rate


def _state_bytes(sim: ss.Simulator) -> int:
    arrays = [v for v in vars(sim).values() if isinstance(v, np.ndarray)] + list(sim.states)
    return int(sum(a.nbytes for a in arrays))


def robots_sweep(counts) -> list[dict]:
    rows = []
    for n in counts:
        sim = ss.Simulator(pc.square_scenario(n, side=400.0, comm_range=2.0, cell_size=2.0), 1, seed=0)
        cost = _cost(sim, max(2, 20_000 // n))
        tracemalloc.start()
        sim.step(1)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        rows.append({"robots": n, "s_per_robot_step": cost, "step_peak_bytes": peak,
                     "state_bytes": _state_bytes(sim), "pairs": int(len(sim.comms.last_pairs[0]))})
    return rows


def envs_sweep(counts) -> list[dict]:
    rows = []
    for e in counts:
        sim = ss.Simulator(pc.square_scenario(64), e, seed=0)
        rows.append({"envs": e, "robots": 64, "s_per_robot_step": _cost(sim, max(2, 20_000 // (64 * e)))})
    return rows


def edges_sweep(edges) -> list[dict]:
    rows = []
    for m in edges:
        sim = ss.Simulator(pc.obstacle_scenario(1000, m), 1, seed=0)
        rows.append({"edges": sim.arena.n_edges, "robots": 1000, "s_per_robot_step": _cost(sim, 20)})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer points")
    ap.add_argument("--out", help="also write the JSON here")
    a = ap.parse_args()
    robots = (256, 4096, 16384) if a.quick else (256, 1024, 4096, 16384)
    envs = (1, 16, 256) if a.quick else (1, 4, 16, 64, 256)
    edges = (4, 500) if a.quick else (4, 20, 100, 252, 500)
    r, e, g = robots_sweep(robots), envs_sweep(envs), edges_sweep(edges)
    out = {"machine": pc.machine(), "robots": r, "envs": e, "edges": g,
           "robots_cost_growth": r[-1]["s_per_robot_step"] / r[0]["s_per_robot_step"],
           "robots_peak_bytes_per_robot": [row["step_peak_bytes"] / row["robots"] for row in r],
           "edges_cost_ratio": g[-1]["s_per_robot_step"] / g[0]["s_per_robot_step"]}
    text = json.dumps(out, indent=1)
    if a.out:
        with open(a.out, "w") as f:
            f.write(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
