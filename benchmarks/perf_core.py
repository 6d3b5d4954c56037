"""The batched core against two hand-written numba loops of the same laws, in one run.

64 envs x 64 Lorenz robots in a 20 m square, coverage on, no communication. Prints JSON with the
robot-steps per second of ``Simulator.step`` and of the loops of ``benchmarks/yardstick_numba.py``:
``yardstick`` (marks the sensor disk, as the simulator does) and ``cell_loop`` (marks only the cell
under each robot, the least a coverage step can do), and the ratios ``ratio_yardstick``,
``ratio_cell_loop``.

Usage: ``python benchmarks/perf_core.py [--envs 64] [--robots 64] [--steps 50]``
"""

from __future__ import annotations

import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import perf_common as pc  # noqa: E402

import swarmsearch as ss  # noqa: E402


def core_rate(n_envs: int, n_robots: int, steps: int) -> float:
    """Robot-steps per second of ``Simulator.step(steps)`` (best of 5)."""
    sim = ss.Simulator(pc.square_scenario(n_robots), n_envs, seed=0)
    sim.step(5)
    return pc.best_rate(lambda: sim.step(steps), steps * n_envs * n_robots)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--robots", type=int, default=64)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--no-yardstick", action="store_true", help="skip the numba loops")
    a = ap.parse_args()
    out = {"machine": pc.machine(), "envs": a.envs, "robots": a.robots}
    ours = out["simulator_robot_steps_per_s"] = core_rate(a.envs, a.robots, a.steps)
    if not a.no_yardstick:
        import yardstick_numba

        y = out["yardstick_robot_steps_per_s"] = yardstick_numba.rate(a.envs, a.robots)
        c = out["cell_loop_robot_steps_per_s"] = yardstick_numba.rate_cell(a.envs, a.robots)
        out["ratio_yardstick"] = ours / y
        out["ratio_cell_loop"] = ours / c
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
