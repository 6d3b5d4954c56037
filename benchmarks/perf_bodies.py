"""The cost of robot-robot contact (``[sim] collisions = "reflect"``) and how it grows with the team.

Two figures, in interleaved rounds (one block of each configuration per round, the best block of each
kept, so that load on a shared machine spreads over all of them):

* 1,000 bodies (r = 0.1 m, 4 m² of arena per robot) with ``reflect`` against the same run with ``none``
  (target: reflect <= 1.5x none per step);
* the time per robot-step with ``reflect`` from 256 to 16,384 robots at the same density (target: growth
  <= 1.3x), the contact pairs found by the radio's cell list.

Run from the repository root::

    python benchmarks/perf_bodies.py [--rounds 3] [--steps 200] [--sizes 256,1024,4096,16384]

Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import swarmsearch as ss  # noqa: E402
from perf_common import machine  # noqa: E402
from swarmsearch.config.scenario import load_scenario_dict  # noqa: E402


def scenario(robots: int, collisions: str) -> ss.Scenario:
    """``robots`` Lorenz bodies of 0.1 m in an empty square of 4 m² per robot, steps of 0.02 m."""
    side = math.sqrt(4.0 * robots)
    return load_scenario_dict({
        "name": f"bodies-{robots}-{collisions}",
        "arena": {"boundary": [[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]},
        "sim": {"dt": 0.02, "cell_size": 1.0, "collisions": collisions},
        "robots": [{"count": robots, "radius": 0.1, "speed": 1.0, "state_jitter": 0.5, "sensor_radius": 0.25}]})


def block(sim: ss.Simulator, steps: int) -> float:
    """Seconds per robot-step of ``steps`` steps."""
    t0 = time.perf_counter()
    sim.step(steps)
    return (time.perf_counter() - t0) / (steps * sim.n_robots)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--sizes", default="256,1024,4096,16384")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    configs = {("none", 1000): None, ("reflect", 1000): None, **{("reflect", n): None for n in sizes}}
    sims = {key: ss.Simulator(scenario(key[1], key[0]), seed=0) for key in configs}
    for sim in sims.values():
        sim.step(5)  # compiled and warm
    best = {key: math.inf for key in sims}
    for _ in range(args.rounds):
        for key, sim in sims.items():
            steps = max(20, args.steps * 1000 // key[1])
            best[key] = min(best[key], block(sim, steps))
    contacts = {f"{k[0]}-{k[1]}": int(sims[k].state.contacts.sum()) for k in sims}
    ratio = best["reflect", 1000] / best["none", 1000]
    growth = best["reflect", sizes[-1]] / best["reflect", sizes[0]]
    print(json.dumps({
        "ns_per_robot_step": {f"{k[0]}-{k[1]}": round(v * 1e9, 1) for k, v in best.items()},
        "reflect_over_none_1000": round(ratio, 3), "target_reflect_over_none": 1.5,
        f"growth_{sizes[0]}_to_{sizes[-1]}": round(growth, 3), "target_growth": 1.3,
        "contacts": contacts, "rounds": args.rounds, "machine": machine()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
