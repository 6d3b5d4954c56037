"""Target 1: the batched core against the numba yardstick.

64 envs x 64 Lorenz robots in a 20 m square, coverage on, no communication. Prints JSON with the
robot-steps per second of ``Simulator.step`` and of ``benchmarks/yardstick_numba.py`` (measured in
the same run) and their ratio.

Both backends are measured (numba when it is installed); ``ratio`` is the numba backend's when there
is one, ``ratio_numpy`` the numpy backend's.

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
from swarmsearch.sim.simulator import resolve_backend  # noqa: E402


def core_rate(n_envs: int, n_robots: int, steps: int, backend: str = "numpy") -> float:
    """Robot-steps per second of ``Simulator.step(steps)`` (best of 5) on a backend."""
    sim = ss.Simulator(pc.square_scenario(n_robots), n_envs, seed=0, backend=backend)
    sim.step(5)
    return pc.best_rate(lambda: sim.step(steps), steps * n_envs * n_robots)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--robots", type=int, default=64)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--no-yardstick", action="store_true", help="skip the numba loop")
    a = ap.parse_args()
    backends = ["numpy"] + (["numba"] if resolve_backend("auto") == "numba" else [])
    out = {"machine": pc.machine(), "envs": a.envs, "robots": a.robots}
    for backend in backends:
        out[f"simulator_{backend}_robot_steps_per_s"] = core_rate(a.envs, a.robots, a.steps, backend)
    if not a.no_yardstick:
        import yardstick_numba

        y = out["yardstick_robot_steps_per_s"] = yardstick_numba.rate(a.envs, a.robots)
        out["ratio_numpy"] = out["simulator_numpy_robot_steps_per_s"] / y
        out["ratio"] = out[f"simulator_{backends[-1]}_robot_steps_per_s"] / y
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
