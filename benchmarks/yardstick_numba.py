"""The yardstick: a hand-written single-core numba loop of the core work of one step.

Per robot and step: one RK4 step of the Lorenz system, the unicycle move ``v dt (cos th, sin th)``,
mirror reflection off the four walls of a square arena (heading map ``(sigma, phi)`` updated), and
the coverage mark of the sensor disk on the grid (cells covered, visits counted when a cell enters
the footprint). This is what ``Simulator.step`` does for the ``perf_core`` scenario, with nothing
general: fixed system, fixed arena, no Python between robots.

:func:`run_cell` is the minimal loop of the same laws: it marks only the cell under each robot (a
visit when the robot enters another cell), the least work a coverage step can do.

Usage: ``python benchmarks/yardstick_numba.py`` prints the robot-steps per second of both as JSON.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
from numba import njit

__all__ = ["run", "run_cell", "rate", "rate_cell"]


@njit(cache=True)
def _lorenz(x0, x1, x2):
    return 10.0 * (x1 - x0), x0 * (28.0 - x2) - x1, x0 * x1 - (8.0 / 3.0) * x2


@njit(cache=True)
def _footprint(px, py, side, cell, nx, ny, r2, out):
    reach = int(math.ceil(math.sqrt(r2) / cell)) + 1
    bx, by = int(math.floor(px / cell)), int(math.floor(py / cell))
    k = 0
    for dy in range(-reach, reach + 1):
        for dx in range(-reach, reach + 1):
            cx, cy = bx + dx, by + dy
            ex, ey = (cx + 0.5) * cell - px, (cy + 0.5) * cell - py
            if 0 <= cx < nx and 0 <= cy < ny and ex * ex + ey * ey <= r2:
                out[k] = cy * nx + cx
                k += 1
    for m in range(k, out.shape[0]):
        out[m] = -1


@njit(cache=True)
def run(x, pos, sigma, phi, covered, visits, fp, steps, dt, side, cell, radius):
    """Advance ``steps`` steps in place.

    Args:
        x: ``(E, N, 3)`` Lorenz states. pos: ``(E, N, 2)``. sigma, phi: ``(E, N)``.
        covered: ``(E, C)`` bool; visits: ``(E, C)`` int64; fp: ``(E, N, S)`` current footprints.
    """
    E, N = pos.shape[0], pos.shape[1]
    nx = int(math.ceil(side / cell))
    ny = nx
    r2 = radius * radius
    new = np.empty(fp.shape[2], dtype=np.int64)
    for _ in range(steps):
        for e in range(E):
            for n in range(N):
                th = sigma[e, n] * x[e, n, 2] + phi[e, n]
                px = pos[e, n, 0] + dt * math.cos(th)
                py = pos[e, n, 1] + dt * math.sin(th)
                s, p = sigma[e, n], phi[e, n]
                for _b in range(8):
                    if px < 0.0:
                        px, s, p = -px, -s, math.pi - p
                    elif px > side:
                        px, s, p = 2 * side - px, -s, math.pi - p
                    elif py < 0.0:
                        py, s, p = -py, -s, -p
                    elif py > side:
                        py, s, p = 2 * side - py, -s, -p
                    else:
                        break
                sigma[e, n], phi[e, n] = s, p
                pos[e, n, 0], pos[e, n, 1] = px, py
                a0, a1, a2 = x[e, n, 0], x[e, n, 1], x[e, n, 2]
                k10, k11, k12 = _lorenz(a0, a1, a2)
                k20, k21, k22 = _lorenz(a0 + 0.5 * dt * k10, a1 + 0.5 * dt * k11, a2 + 0.5 * dt * k12)
                k30, k31, k32 = _lorenz(a0 + 0.5 * dt * k20, a1 + 0.5 * dt * k21, a2 + 0.5 * dt * k22)
                k40, k41, k42 = _lorenz(a0 + dt * k30, a1 + dt * k31, a2 + dt * k32)
                x[e, n, 0] = a0 + dt / 6.0 * (k10 + 2 * k20 + 2 * k30 + k40)
                x[e, n, 1] = a1 + dt / 6.0 * (k11 + 2 * k21 + 2 * k31 + k41)
                x[e, n, 2] = a2 + dt / 6.0 * (k12 + 2 * k22 + 2 * k32 + k42)
                _footprint(px, py, side, cell, nx, ny, r2, new)
                for a in range(new.shape[0]):
                    c = new[a]
                    if c < 0:
                        continue
                    covered[e, c] = True
                    seen = False
                    for b in range(fp.shape[2]):
                        if fp[e, n, b] == c:
                            seen = True
                            break
                    if not seen:
                        visits[e, c] += 1
                for a in range(new.shape[0]):
                    fp[e, n, a] = new[a]


@njit(cache=True)
def run_cell(x, pos, sigma, phi, covered, visits, cell_of, steps, dt, side, cell):
    """:func:`run` marking only the cell under each robot (``cell_of`` ``(E, N)`` int, the last one)."""
    E, N = pos.shape[0], pos.shape[1]
    nx = int(math.ceil(side / cell))
    for _ in range(steps):
        for e in range(E):
            for n in range(N):
                th = sigma[e, n] * x[e, n, 2] + phi[e, n]
                px = pos[e, n, 0] + dt * math.cos(th)
                py = pos[e, n, 1] + dt * math.sin(th)
                s, p = sigma[e, n], phi[e, n]
                for _b in range(8):
                    if px < 0.0:
                        px, s, p = -px, -s, math.pi - p
                    elif px > side:
                        px, s, p = 2 * side - px, -s, math.pi - p
                    elif py < 0.0:
                        py, s, p = -py, -s, -p
                    elif py > side:
                        py, s, p = 2 * side - py, -s, -p
                    else:
                        break
                sigma[e, n], phi[e, n] = s, p
                pos[e, n, 0], pos[e, n, 1] = px, py
                a0, a1, a2 = x[e, n, 0], x[e, n, 1], x[e, n, 2]
                k10, k11, k12 = _lorenz(a0, a1, a2)
                k20, k21, k22 = _lorenz(a0 + 0.5 * dt * k10, a1 + 0.5 * dt * k11, a2 + 0.5 * dt * k12)
                k30, k31, k32 = _lorenz(a0 + 0.5 * dt * k20, a1 + 0.5 * dt * k21, a2 + 0.5 * dt * k22)
                k40, k41, k42 = _lorenz(a0 + dt * k30, a1 + dt * k31, a2 + dt * k32)
                x[e, n, 0] = a0 + dt / 6.0 * (k10 + 2 * k20 + 2 * k30 + k40)
                x[e, n, 1] = a1 + dt / 6.0 * (k11 + 2 * k21 + 2 * k31 + k41)
                x[e, n, 2] = a2 + dt / 6.0 * (k12 + 2 * k22 + 2 * k32 + k42)
                cx = min(max(int(math.floor(px / cell)), 0), nx - 1)
                cy = min(max(int(math.floor(py / cell)), 0), nx - 1)
                c = cy * nx + cx
                if c != cell_of[e, n]:
                    covered[e, c] = True
                    visits[e, c] += 1
                    cell_of[e, n] = c


def rate_cell(n_envs: int = 64, n_robots: int = 64, steps: int = 200, side: float = 20.0, cell: float = 0.5,
              dt: float = 0.01, repeats: int = 5) -> float:
    """Best robot-steps per second of :func:`run_cell` over ``repeats`` runs (after a warm-up)."""
    rng = np.random.default_rng(0)
    x = np.array([0.10, 0.265, 0.27]) + rng.uniform(-0.5, 0.5, (n_envs, n_robots, 3))
    pos = rng.uniform(0.5, side - 0.5, (n_envs, n_robots, 2))
    sigma = np.ones((n_envs, n_robots))
    phi = np.zeros((n_envs, n_robots))
    nx = int(math.ceil(side / cell))
    covered = np.zeros((n_envs, nx * nx), dtype=bool)
    visits = np.zeros((n_envs, nx * nx), dtype=np.int64)
    cell_of = np.full((n_envs, n_robots), -1, dtype=np.int64)
    run_cell(x, pos, sigma, phi, covered, visits, cell_of, 2, dt, side, cell)  # compile / warm up
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_cell(x, pos, sigma, phi, covered, visits, cell_of, steps, dt, side, cell)
        best = max(best, steps * n_envs * n_robots / (time.perf_counter() - t0))
    return best


def rate(n_envs: int = 64, n_robots: int = 64, steps: int = 200, side: float = 20.0, cell: float = 0.5,
         radius: float = 0.25, dt: float = 0.01, repeats: int = 5) -> float:
    """Best robot-steps per second over ``repeats`` runs of ``steps`` steps (after a warm-up)."""
    rng = np.random.default_rng(0)
    x = np.array([0.10, 0.265, 0.27]) + rng.uniform(-0.5, 0.5, (n_envs, n_robots, 3))
    pos = rng.uniform(0.5, side - 0.5, (n_envs, n_robots, 2))
    sigma = np.ones((n_envs, n_robots))
    phi = np.zeros((n_envs, n_robots))
    nx = int(math.ceil(side / cell))
    covered = np.zeros((n_envs, nx * nx), dtype=bool)
    visits = np.zeros((n_envs, nx * nx), dtype=np.int64)
    reach = int(math.ceil(radius / cell)) + 1
    fp = np.full((n_envs, n_robots, (2 * reach + 1) ** 2), -1, dtype=np.int64)
    run(x, pos, sigma, phi, covered, visits, fp, 2, dt, side, cell, radius)  # compile / warm up
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        run(x, pos, sigma, phi, covered, visits, fp, steps, dt, side, cell, radius)
        best = max(best, steps * n_envs * n_robots / (time.perf_counter() - t0))
    return best


if __name__ == "__main__":
    print(json.dumps({"yardstick_numba_robot_steps_per_s": rate(), "cell_loop_robot_steps_per_s": rate_cell()}))
