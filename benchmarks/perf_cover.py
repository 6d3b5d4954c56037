"""What the coverage law of figure 1 costs, on the robots' own paths.

Records ``--steps`` steps of the positions of ``perf_core.py``'s run (64 envs x 64 Lorenz robots,
20 m square, 0.5 m cells, 0.25 m sensors), then replays them through the coverage law of the step
kernel (:mod:`swarmsearch.world.cover`), compiled as the kernel's body is (no reference counting),
and prints JSON, all in CPU time per robot-step [ns]:

* ``law``: what the kernel does per robot, :func:`~swarmsearch.world.cover.unchanged` and, where the
  robot left its slack, :func:`~swarmsearch.world.cover.refresh` (``refresh_fraction`` of the
  robot-steps);
* ``refresh_every_step``: :func:`refresh` for every robot-step (its cost per refresh);
* ``footprint_only``: :func:`~swarmsearch.world.cover.footprint_into` alone, every robot-step;
* ``cell_mark``: marking the cell under the robot, as the cell loop of ``yardstick_numba.py`` does;
* ``replay``: reading the recorded positions only (subtract it from the others).

Usage: ``python benchmarks/perf_cover.py [--steps 100] [--repeats 7]``
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np
from numba import njit

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import perf_common as pc  # noqa: E402

import swarmsearch as ss  # noqa: E402
from swarmsearch.world.cover import footprint_into, refresh, unchanged  # noqa: E402

_BODY = {"cache": False, "error_model": "numpy", "_nrt": False}


@njit(**_BODY)
def _law(P, r2, grid, footprint, anchor, slots, covered, visits, counts, maps, every_step):
    """The kernel's coverage law over the recorded positions ``P`` ``(T, E, N, 2)``; returns the refreshes."""
    n_refresh = 0
    for t in range(P.shape[0]):
        for e in range(P.shape[1]):
            for n in range(P.shape[2]):
                px, py = P[t, e, n, 0], P[t, e, n, 1]
                if every_step or not unchanged(anchor, e, n, px, py):
                    n_refresh += 1
                    refresh(px, py, r2, grid, footprint, anchor, e, n, slots, covered, visits, counts, maps, False)
    return n_refresh


@njit(**_BODY)
def _footprints(P, r2, grid, footprint, slots):
    """:func:`footprint_into` for every recorded position (the slacks summed, so that none is dropped)."""
    total = 0.0
    for t in range(P.shape[0]):
        for e in range(P.shape[1]):
            for n in range(P.shape[2]):
                changed, slack = footprint_into(P[t, e, n, 0], P[t, e, n, 1], r2, grid.gf, grid.gi, grid.padded,
                                                grid.offsets, footprint, e, n, slots)
                total += slack + changed
    return total


@njit(**_BODY)
def _cell_marks(P, cell, nx, covered, visits, cell_of):
    """The cell loop's coverage: mark the cell under each robot, a visit when it enters another."""
    for t in range(P.shape[0]):
        for e in range(P.shape[1]):
            for n in range(P.shape[2]):
                cx = min(max(int(math.floor(P[t, e, n, 0] / cell)), 0), nx - 1)
                cy = min(max(int(math.floor(P[t, e, n, 1] / cell)), 0), nx - 1)
                c = cy * nx + cx
                if c != cell_of[e, n]:
                    covered[e, c] = True
                    visits[e, c] += 1
                    cell_of[e, n] = c


@njit(**_BODY)
def _replay(P):
    total = 0.0
    for t in range(P.shape[0]):
        for e in range(P.shape[1]):
            for n in range(P.shape[2]):
                total += P[t, e, n, 0] * P[t, e, n, 1]
    return total


def _best(fn, work: int, repeats: int) -> tuple[float, object]:
    """Least CPU time per unit of ``work`` [ns] over ``repeats`` calls (after one warm-up call)."""
    result = fn()
    best = math.inf
    for _ in range(repeats):
        t0 = time.process_time()
        result = fn()
        best = min(best, time.process_time() - t0)
    return best * 1e9 / work, result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--robots", type=int, default=64)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=7)
    a = ap.parse_args()
    sim = ss.Simulator(pc.square_scenario(a.robots), a.envs, seed=0)
    sim.step(5)
    P = np.empty((a.steps, a.envs, a.robots, 2))
    for t in range(a.steps):
        sim.step(1)
        P[t] = sim.positions
    grid, view = sim.model.grid, sim.state.kernel_view()
    covered, visits, footprint, anchor, counts, maps = view[5], view[6], view[7], view[8], view[11], view[12]
    r2 = float(sim.model.robots.r2[0])
    slots = np.zeros(footprint.shape[2], dtype=np.int64)
    work = P.shape[0] * P.shape[1] * P.shape[2]
    out: dict = {"machine": pc.machine(), "envs": a.envs, "robots": a.robots, "steps": a.steps,
                 "stencil_slots": int(footprint.shape[2])}
    out["law_ns"], n_refresh = _best(lambda: _law(P, r2, grid, footprint, anchor, slots, covered, visits, counts,
                                                  maps, False), work, a.repeats)
    out["refresh_fraction"] = n_refresh / work
    out["refresh_every_step_ns"], _ = _best(lambda: _law(P, r2, grid, footprint, anchor, slots, covered, visits,
                                                         counts, maps, True), work, a.repeats)
    out["footprint_only_ns"], _ = _best(lambda: _footprints(P, r2, grid, footprint, slots), work, a.repeats)
    nx = grid.gi[0]
    cell_of = np.full((a.envs, a.robots), -1, dtype=np.int64)
    c_cov, c_vis = np.zeros_like(covered), np.zeros_like(visits)
    out["cell_mark_ns"], _ = _best(lambda: _cell_marks(P, float(grid.gf[2]), nx, c_cov, c_vis, cell_of), work,
                                   a.repeats)
    out["replay_ns"], _ = _best(lambda: _replay(P), work, a.repeats)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
