"""How reliably a team scenario's run finds its targets: the README's first run over many seeds.

Runs ``SCENARIO`` for seeds ``0 .. N-1`` in one batched simulator (env ``s`` runs exactly like
``swarmsearch run SCENARIO --seed s``) and prints JSON: per seed the time each target was found and
the time every robot knew it, and over the seeds how many found every target, and the median and
90th percentile of the time the last target was found and the time every robot knew every target
(``null`` where that is not reached by the end of some runs).

Usage: ``python benchmarks/mission_seeds.py [SCENARIO] [--seeds 64]`` (default ``yard-team``).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import swarmsearch as ss


def _times(row: np.ndarray) -> list[float | None]:
    return [None if not np.isfinite(v) else round(float(v), 2) for v in row]


def _quantile(values: np.ndarray, q: float) -> float | None:
    """The q-quantile, ``None`` where it falls on a run that never got there (inf)."""
    v = float(np.quantile(values, q, method="inverted_cdf"))
    return None if not np.isfinite(v) else round(v, 1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="yard-team")
    ap.add_argument("--seeds", type=int, default=64)
    a = ap.parse_args()
    sc = ss.load_scenario(a.scenario)
    t0 = time.perf_counter()
    sim = ss.Simulator(sc, n_envs=a.seeds, seed=list(range(a.seeds)))
    sim.step(sc.sim.steps)
    wall = time.perf_counter() - t0
    d = sim.discovery
    found, known = d.found_time, d.all_known_time
    last_found = np.where(np.isfinite(found).all(axis=1), np.nan_to_num(found, nan=0.0).max(axis=1), np.inf)
    last_known = np.where(np.isfinite(known).all(axis=1), np.nan_to_num(known, nan=0.0).max(axis=1), np.inf)
    out = {
        "scenario": sc.name, "duration": sc.sim.duration, "robots": sim.n_robots, "targets": d.n_targets,
        "seeds": a.seeds, "wall_time_s": round(wall, 1),
        "all_found": int(np.isfinite(last_found).sum()),
        "all_known": int(np.isfinite(last_known).sum()),
        "last_found_median": _quantile(last_found, 0.5), "last_found_p90": _quantile(last_found, 0.9),
        "all_known_median": _quantile(last_known, 0.5), "all_known_p90": _quantile(last_known, 0.9),
        "coverage_median": round(float(np.median(sim.coverage)), 3),
        "per_seed": [{"seed": s, "found": _times(found[s]), "all_known": _times(known[s])} for s in range(a.seeds)],
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
